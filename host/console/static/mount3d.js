// The 3D view (seed 002's interactive model): the mount with its axes at the angles the board
// reports, inside the sky of this instant.  World frame: x east, y up, z south (north is -z).
//
// Equatorial mount (host/pointing/geometry.py's convention): with the pole P, the equator's
// meridian point M and its west point W, the tube points along
//   d = cos(a2) (cos(a1) M + sin(a1) W) + sin(a2) P
// for the HA-axis angle a1 and the Dec-axis angle a2 (|a2| > 90 deg: the west pier side, the same
// sky from the flipped axes), and sits on the Dec axis's end u = sin(a1) M - cos(a1) W, the
// counterweight on the other: at HA 6h with the counterweight down the tube is above.
// Alt-az mount: a1 = azimuth (from north through east), a2 = altitude.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

const R_SKY = 30;
const D2R = Math.PI / 180;

export function equatorialBasis(latDeg) {
  const f = latDeg * D2R;
  return { P: new THREE.Vector3(0, Math.sin(f), -Math.cos(f)),
           M: new THREE.Vector3(0, Math.cos(f), Math.sin(f)),
           W: new THREE.Vector3(-1, 0, 0) };
}

// the direction of hour angle ha and declination dec (radians) in the world frame
export function hdDirection(B, ha, dec, out = new THREE.Vector3()) {
  return out.set(0, 0, 0).addScaledVector(B.M, Math.cos(dec) * Math.cos(ha))
    .addScaledVector(B.W, Math.cos(dec) * Math.sin(ha)).addScaledVector(B.P, Math.sin(dec));
}

function label(text, color = "#9fb0c8") {
  const c = document.createElement("canvas");
  c.width = c.height = 64;
  const g = c.getContext("2d");
  g.fillStyle = color; g.font = "bold 40px sans-serif"; g.textAlign = "center"; g.textBaseline = "middle";
  g.fillText(text, 32, 34);
  const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c), depthWrite: false }));
  s.scale.set(2.2, 2.2, 1);
  return s;
}

function ring(color) {
  const c = document.createElement("canvas");
  c.width = c.height = 64;
  const g = c.getContext("2d");
  g.strokeStyle = color; g.lineWidth = 5;
  g.beginPath(); g.arc(32, 32, 24, 0, 2 * Math.PI); g.stroke();
  const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c), depthTest: false }));
  s.scale.set(2.0, 2.0, 1);
  return s;
}

function along(mesh, dir) {            // turn a y-aligned mesh to point along dir
  mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dir.clone().normalize());
}

export class MountView {
  constructor(el, cfg, stars) {
    this.el = el;
    this.altaz = cfg.mount_type === "altaz";
    this.B = equatorialBasis(cfg.latitude_deg);
    this.stars = stars;
    const r = this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    r.setPixelRatio(window.devicePixelRatio || 1);
    el.appendChild(r.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x05070c);
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.1, 200);
    this.camera.position.set(5.5, 3.2, 6.5);
    this.controls = new OrbitControls(this.camera, r.domElement);
    this.controls.target.set(0, 2.6, 0);
    this.controls.update();
    this.scene.add(new THREE.HemisphereLight(0xbfd4ff, 0x202830, 1.4));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(5, 10, 7);
    this.scene.add(sun);
    this._ground();
    this._sky();
    this.mount = this.altaz ? this._altaz() : this._german();
    this.pivot = new THREE.Vector3(0, 1.8, 0);
    const lineGeo = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3(0, 1, 0)]);
    this.beam = new THREE.Line(lineGeo, new THREE.LineBasicMaterial({ color: 0x7fb2ff, transparent: true, opacity: 0.7 }));
    this.scene.add(this.beam);
    this.targetMark = ring("#ffcf5c"); this.targetMark.visible = false; this.scene.add(this.targetMark);
    this.pointMark = ring("#7fb2ff"); this.scene.add(this.pointMark);
    this.path = null;
    this.frame = null;
    new ResizeObserver(() => this._resize()).observe(el);
    this._resize();
    const loop = () => { this.renderer.render(this.scene, this.camera); requestAnimationFrame(loop); };
    loop();
  }

  _resize() {
    const w = this.el.clientWidth || 600, h = this.el.clientHeight || 440;
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  _ground() {
    const g = new THREE.Mesh(new THREE.CircleGeometry(R_SKY, 96),
      new THREE.MeshLambertMaterial({ color: 0x1b2a1e, transparent: true, opacity: 0.82, side: THREE.DoubleSide }));
    g.rotation.x = -Math.PI / 2;
    this.scene.add(g);
    for (const [t, x, z] of [["N", 0, -1], ["E", 1, 0], ["S", 0, 1], ["W", -1, 0]]) {
      const s = label(t, t === "N" ? "#ffcf5c" : "#9fb0c8");
      s.position.set(x * (R_SKY - 2), 1.0, z * (R_SKY - 2));
      this.scene.add(s);
    }
  }

  _sky() {
    // celestial equator and the pole: the frame the stars turn in
    const eq = [];
    for (let k = 0; k <= 180; k++) eq.push(hdDirection(this.B, k * 2 * Math.PI / 180, 0).multiplyScalar(R_SKY));
    this.scene.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(eq),
      new THREE.LineBasicMaterial({ color: 0x2c4a6e })));
    const pole = label("P", "#5b7fae");
    pole.position.copy(this.B.P).multiplyScalar(R_SKY);
    this.scene.add(pole);
    // stars in magnitude bins (PointsMaterial has one size each)
    this.starBins = [];
    for (const [lo, hi, size] of [[-9, 1, 5], [1, 2, 3.6], [2, 3, 2.6], [3, 4, 1.9], [4, 9, 1.3]]) {
      const sel = this.stars.filter(s => s[2] >= lo && s[2] < hi);
      const geo = new THREE.BufferGeometry();
      geo.setAttribute("position", new THREE.BufferAttribute(new Float32Array(sel.length * 3), 3));
      const pts = new THREE.Points(geo, new THREE.PointsMaterial({ color: 0xe8eeff, size, sizeAttenuation: false }));
      this.scene.add(pts);
      this.starBins.push({ sel, geo });
    }
  }

  _german() {
    const m = {};
    const mat = new THREE.MeshStandardMaterial({ color: 0x8892a6, metalness: 0.3, roughness: 0.6 });
    const dark = new THREE.MeshStandardMaterial({ color: 0x2e3648, metalness: 0.2, roughness: 0.7 });
    const white = new THREE.MeshStandardMaterial({ color: 0xdfe6f2, roughness: 0.5 });
    const pier = new THREE.Mesh(new THREE.CylinderGeometry(0.25, 0.35, 1.6, 24), dark);
    pier.position.y = 0.8;
    this.scene.add(pier);
    m.polar = new THREE.Mesh(new THREE.CylinderGeometry(0.2, 0.2, 1.0, 24), mat);
    m.decAxis = new THREE.Mesh(new THREE.CylinderGeometry(0.14, 0.14, 1.1, 20), mat);
    m.cwShaft = new THREE.Mesh(new THREE.CylinderGeometry(0.05, 0.05, 1.3, 12), mat);
    m.cw = new THREE.Mesh(new THREE.CylinderGeometry(0.26, 0.26, 0.3, 24), dark);
    m.tube = new THREE.Mesh(new THREE.CylinderGeometry(0.34, 0.34, 2.8, 32, 1, true), white);
    m.tube.material.side = THREE.DoubleSide;
    m.cap = new THREE.Mesh(new THREE.TorusGeometry(0.34, 0.04, 8, 32), new THREE.MeshStandardMaterial({ color: 0x7fb2ff }));
    for (const k of ["polar", "decAxis", "cwShaft", "cw", "tube", "cap"]) this.scene.add(m[k]);
    return m;
  }

  _altaz() {
    const m = {};
    const mat = new THREE.MeshStandardMaterial({ color: 0x8892a6, metalness: 0.3, roughness: 0.6 });
    const dark = new THREE.MeshStandardMaterial({ color: 0x2e3648, metalness: 0.2, roughness: 0.7 });
    const white = new THREE.MeshStandardMaterial({ color: 0xdfe6f2, roughness: 0.5 });
    const base = new THREE.Mesh(new THREE.CylinderGeometry(0.6, 0.7, 0.9, 32), dark);
    base.position.y = 0.45;
    this.scene.add(base);
    m.fork = new THREE.Group();
    const plate = new THREE.Mesh(new THREE.BoxGeometry(1.7, 0.15, 0.6), mat);
    plate.position.y = 0.95;
    const armL = new THREE.Mesh(new THREE.BoxGeometry(0.14, 1.0, 0.5), mat);
    armL.position.set(-0.78, 1.45, 0);
    const armR = armL.clone(); armR.position.x = 0.78;
    m.fork.add(plate, armL, armR);
    m.tube = new THREE.Mesh(new THREE.CylinderGeometry(0.42, 0.42, 2.6, 32, 1, true), white);
    m.tube.material.side = THREE.DoubleSide;
    m.cap = new THREE.Mesh(new THREE.TorusGeometry(0.42, 0.04, 8, 32), new THREE.MeshStandardMaterial({ color: 0x7fb2ff }));
    this.scene.add(m.fork, m.tube, m.cap);
    return m;
  }

  // the mount's axes and the sky from one frame of the live stream
  update(f) {
    if (!f.connected) return;
    this.frame = f;
    const a1 = f.axes[0].angle_deg * D2R, a2 = f.axes[1].angle_deg * D2R;
    const m = this.mount;
    let d;
    if (this.altaz) {
      d = new THREE.Vector3(Math.sin(a1) * Math.cos(a2), Math.sin(a2), -Math.cos(a1) * Math.cos(a2));
      m.fork.rotation.y = -a1;
      this.pivot.set(0, 1.65, 0);
      m.tube.position.copy(this.pivot);
    } else {
      const B = this.B;
      d = new THREE.Vector3().addScaledVector(B.M, Math.cos(a2) * Math.cos(a1))
        .addScaledVector(B.W, Math.cos(a2) * Math.sin(a1)).addScaledVector(B.P, Math.sin(a2));
      const u = new THREE.Vector3().addScaledVector(B.M, Math.sin(a1)).addScaledVector(B.W, -Math.cos(a1));
      const top = new THREE.Vector3(0, 1.7, 0);
      m.polar.position.copy(top); along(m.polar, B.P);
      this.pivot.copy(top).addScaledVector(B.P, 0.45);
      m.decAxis.position.copy(this.pivot).addScaledVector(u, 0.3); along(m.decAxis, u);
      m.cwShaft.position.copy(this.pivot).addScaledVector(u, -0.9); along(m.cwShaft, u);
      m.cw.position.copy(this.pivot).addScaledVector(u, -1.35); along(m.cw, u);
      m.tube.position.copy(this.pivot).addScaledVector(u, 0.95);
    }
    along(m.tube, d);
    m.cap.position.copy(m.tube.position).addScaledVector(d, 1.35);
    m.cap.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), d);
    const far = d.clone().multiplyScalar(R_SKY - 0.5);
    this.beam.geometry.setFromPoints([m.tube.position.clone(), far]);
    this.pointMark.position.copy(far);
    this.tubeDirection = d;
    this._stars(f);
  }

  _stars(f) {
    const lst = f.lst_h * 15 * D2R, v = new THREE.Vector3();
    for (const bin of this.starBins) {
      const a = bin.geo.attributes.position.array;
      bin.sel.forEach((s, i) => {
        hdDirection(this.B, lst - s[0] * 15 * D2R, s[1] * D2R, v).multiplyScalar(R_SKY);
        a[3 * i] = v.x; a[3 * i + 1] = v.y; a[3 * i + 2] = v.z;
      });
      bin.geo.attributes.position.needsUpdate = true;
      bin.geo.computeBoundingSphere();
    }
    if (f.target) {
      hdDirection(this.B, lst - f.target.ra_h * 15 * D2R, f.target.dec_deg * D2R, this.targetMark.position)
        .multiplyScalar(R_SKY - 0.6);
      this.targetMark.visible = true;
    } else this.targetMark.visible = false;
    if (this.pathPoints) {
      const pts = this.pathPoints.map(p => hdDirection(this.B, lst - p[1] * 15 * D2R, p[2] * D2R).multiplyScalar(R_SKY - 0.4));
      if (!this.path) {
        this.path = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0xff9f43 }));
        this.scene.add(this.path);
      }
      this.path.geometry.setFromPoints(pts);
    } else if (this.path) { this.scene.remove(this.path); this.path = null; }
  }

  setPath(points) { this.pathPoints = points && points.length ? points : null; }
}
