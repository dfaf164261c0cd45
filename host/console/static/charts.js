// 2D panels drawn on canvases: the chart of the sky around the pointing (gnomonic, north up,
// east left, as the eyepiece of a finder without a diagonal shows it), a time-series plot (guide
// graph), the PEC model's curve and the pointing model's residuals.
const D2R = Math.PI / 180;
const C = { bg: "#0e1420", grid: "#223048", axis: "#7b879c", star: "#e8eeff", ra: "#7fb2ff", dec: "#ff9f43",
            target: "#ffcf5c", path: "#ff9f43", pointing: "#7fb2ff", text: "#9fb0c8" };

function ctx(canvas) {
  const g = canvas.getContext("2d");
  g.fillStyle = C.bg; g.fillRect(0, 0, canvas.width, canvas.height);
  g.font = "11px system-ui, sans-serif";
  return g;
}

// gnomonic projection of (ra, dec) about (ra0, dec0), radians -> (xi east, eta north) or null behind
export function gnomonic(ra, dec, ra0, dec0) {
  const cd = Math.cos(dec), c = Math.sin(dec0) * Math.sin(dec) + Math.cos(dec0) * cd * Math.cos(ra - ra0);
  if (c <= 0.05) return null;
  return [cd * Math.sin(ra - ra0) / c, (Math.cos(dec0) * Math.sin(dec) - Math.sin(dec0) * cd * Math.cos(ra - ra0)) / c];
}

export function finderChart(canvas, f, stars, path, fovDeg) {
  const g = ctx(canvas), w = canvas.width, h = canvas.height;
  if (!f || !f.connected) { g.fillStyle = C.text; g.fillText("not connected", 10, 20); return; }
  const ra0 = f.ra_h * 15 * D2R, dec0 = f.dec_deg * D2R;
  const scale = (Math.min(w, h) / 2) / Math.tan(fovDeg / 2 * D2R);
  const xy = (ra, dec) => { const p = gnomonic(ra, dec, ra0, dec0); return p && [w / 2 - p[0] * scale, h / 2 - p[1] * scale]; };
  // RA/Dec grid lines every step
  const step = fovDeg <= 2 ? 0.5 : fovDeg <= 5 ? 1 : fovDeg <= 10 ? 2 : 5;
  g.strokeStyle = C.grid; g.lineWidth = 1;
  for (let d = Math.ceil((f.dec_deg - fovDeg) / step) * step; d <= f.dec_deg + fovDeg; d += step) {
    if (Math.abs(d) > 90) continue;
    g.beginPath();
    for (let k = -60; k <= 60; k++) {
      const p = xy(ra0 + k * fovDeg / 30 * D2R / Math.max(0.1, Math.cos(d * D2R)), d * D2R);
      if (p) (k === -60 ? g.moveTo(...p) : g.lineTo(...p));
    }
    g.stroke();
  }
  const raStep = step / Math.max(0.1, Math.cos(dec0));
  for (let r = Math.ceil((f.ra_h * 15 - 2 * fovDeg) / raStep) * raStep; r <= f.ra_h * 15 + 2 * fovDeg; r += raStep) {
    g.beginPath();
    for (let k = -30; k <= 30; k++) {
      const p = xy(r * D2R, dec0 + k * fovDeg / 30 * D2R);
      if (p) (k === -30 ? g.moveTo(...p) : g.lineTo(...p));
    }
    g.stroke();
  }
  // stars: radius by magnitude, named ones labelled
  for (const s of stars) {
    const p = xy(s[0] * 15 * D2R, s[1] * D2R);
    if (!p || p[0] < -5 || p[0] > w + 5 || p[1] < -5 || p[1] > h + 5) continue;
    const r = Math.max(0.8, 4.2 - 0.7 * s[2]);
    g.fillStyle = C.star; g.beginPath(); g.arc(p[0], p[1], r, 0, 2 * Math.PI); g.fill();
    if (s[3]) { g.fillStyle = C.text; g.fillText(s[3], p[0] + r + 3, p[1] - 3); }
  }
  // the moving object's path, ticks every hour, "now" marked
  if (path && path.length > 1) {
    g.strokeStyle = C.path; g.lineWidth = 1.5; g.beginPath();
    let started = false;
    for (const q of path) {
      const p = xy(q[1] * 15 * D2R, q[2] * D2R);
      if (!p) { started = false; continue; }
      started ? g.lineTo(...p) : g.moveTo(...p); started = true;
    }
    g.stroke();
    g.fillStyle = C.path;
    for (const q of path) {
      const p = xy(q[1] * 15 * D2R, q[2] * D2R);
      if (p && Math.abs(((q[0] - f.t) / 3600) % 1) < 1e-6) g.fillRect(p[0] - 1.5, p[1] - 1.5, 3, 3);
    }
  }
  if (f.target) {
    const p = xy(f.target.ra_h * 15 * D2R, f.target.dec_deg * D2R);
    if (p) {
      g.strokeStyle = C.target; g.lineWidth = 1.5;
      g.beginPath(); g.arc(p[0], p[1], 9, 0, 2 * Math.PI); g.stroke();
      g.beginPath(); g.moveTo(p[0] - 14, p[1]); g.lineTo(p[0] - 5, p[1]); g.moveTo(p[0] + 5, p[1]); g.lineTo(p[0] + 14, p[1]);
      g.moveTo(p[0], p[1] - 14); g.lineTo(p[0], p[1] - 5); g.moveTo(p[0], p[1] + 5); g.lineTo(p[0], p[1] + 14); g.stroke();
    }
  }
  g.strokeStyle = C.pointing; g.lineWidth = 1;              // the pointing: the chart's centre
  g.beginPath(); g.arc(w / 2, h / 2, 16, 0, 2 * Math.PI); g.moveTo(w / 2 - 24, h / 2); g.lineTo(w / 2 + 24, h / 2);
  g.moveTo(w / 2, h / 2 - 24); g.lineTo(w / 2, h / 2 + 24); g.stroke();
  g.fillStyle = C.text;
  g.fillText("N ↑  E ←", 8, 14);
  g.fillText(`${fovDeg}° across the short side`, 8, h - 8);
}

// series: [{label, color, points: [[t, y], ...], bars?: bool}], the last `spanS` seconds
export function timeSeries(canvas, series, spanS, unit) {
  const g = ctx(canvas), w = canvas.width, h = canvas.height, L = 36, B = 16;
  let tMax = -Infinity, yMax = 0.5;
  for (const s of series) for (const [t, y] of s.points) { tMax = Math.max(tMax, t); if (y !== null) yMax = Math.max(yMax, Math.abs(y)); }
  if (!isFinite(tMax)) { g.fillStyle = C.text; g.fillText("waiting for data", 10, 20); return; }
  yMax *= 1.15;
  const X = t => L + (w - L - 6) * (1 - (tMax - t) / spanS), Y = y => (h - B) / 2 - y / yMax * ((h - B) / 2 - 6);
  g.strokeStyle = C.grid; g.beginPath();
  for (const f of [-1, -0.5, 0, 0.5, 1]) { g.moveTo(L, Y(f * yMax)); g.lineTo(w - 6, Y(f * yMax)); }
  g.stroke();
  g.fillStyle = C.axis;
  for (const f of [-1, 0, 1]) g.fillText((f * yMax).toFixed(yMax < 5 ? 1 : 0), 2, Y(f * yMax) + 4);
  g.fillText(`-${spanS} s`, L, h - 3); g.fillText("now", w - 30, h - 3); g.fillText(unit, L + 60, h - 3);
  let lx = w - 6;
  for (const s of series) {
    g.strokeStyle = g.fillStyle = s.color; g.lineWidth = 1.5;
    const pts = s.points.filter(p => tMax - p[0] <= spanS);
    if (s.bars) {
      for (const [t, y] of pts) if (y) g.fillRect(X(t) - 1.5, Math.min(Y(0), Y(y)), 3, Math.abs(Y(y) - Y(0)));
    } else {
      g.beginPath();
      let pen = false;
      for (const [t, y] of pts) {
        if (y === null) { pen = false; continue; }
        pen ? g.lineTo(X(t), Y(y)) : g.moveTo(X(t), Y(y));
        pen = true;
      }
      g.stroke();
    }
    const tw = g.measureText(s.label).width; lx -= tw + 8; g.fillText(s.label, lx, 12);
  }
}

// the learned PEC model (skyaxis:pec report) over its longest period
export function pePlot(canvas, rep) {
  const g = ctx(canvas), w = canvas.width, h = canvas.height;
  const comps = rep && rep.model ? rep.model.components.filter(c => c.period_s) : [];
  if (!comps.length) {
    g.fillStyle = C.text;
    g.fillText(rep ? "no PEC model: record while guiding, then learn (skyaxis:pec.record / pec.learn)" : "not connected", 10, 20);
    return;
  }
  const P = Math.max(...comps.map(c => c.period_s)), n = 300;
  const e = t => comps.reduce((s, c) => s + c.amplitude_arcsec * Math.cos(2 * Math.PI * t / c.period_s - c.phase_deg * D2R), 0);
  const ys = Array.from({ length: n + 1 }, (_, k) => e(k * P / n));
  const yMax = Math.max(0.2, ...ys.map(Math.abs)) * 1.15;
  const X = k => 36 + (w - 42) * k / n, Y = y => h / 2 - y / yMax * (h / 2 - 14);
  g.strokeStyle = C.grid; g.beginPath(); g.moveTo(36, Y(0)); g.lineTo(w - 6, Y(0)); g.stroke();
  g.strokeStyle = C.ra; g.lineWidth = 1.5; g.beginPath();
  ys.forEach((y, k) => k ? g.lineTo(X(k), Y(y)) : g.moveTo(X(k), Y(y))); g.stroke();
  g.fillStyle = C.axis;
  g.fillText(`±${yMax.toFixed(2)}"`, 2, 12);
  g.fillText(`one period ${P.toFixed(1)} s · ${comps.length} terms · ${rep.playing ? "playing" : "not playing"}`, 40, h - 4);
}

// the pointing model's residuals (skyaxis:pointing report): axis 1 against axis 2, arcsec
export function residualPlot(canvas, rep) {
  const g = ctx(canvas), w = canvas.width, h = canvas.height;
  const fit = rep && rep.fit;
  if (!fit || !fit.residuals_arcsec || !fit.residuals_arcsec.length) {
    g.fillStyle = C.text;
    g.fillText(rep ? `no pointing model yet (${rep.points} points): Sync on stars to add points` : "not connected", 10, 20);
    return;
  }
  const res = fit.residuals_arcsec, rej = new Set(fit.rejected || []);
  const m = Math.max(1, ...res.flat().map(Math.abs)) * 1.2, cx = h / 2 + 10, cy = h / 2, s = (h / 2 - 12) / m;
  g.strokeStyle = C.grid; g.beginPath();
  g.moveTo(cx - m * s, cy); g.lineTo(cx + m * s, cy); g.moveTo(cx, cy - m * s); g.lineTo(cx, cy + m * s); g.stroke();
  g.beginPath(); g.arc(cx, cy, fit.rms_arcsec * s, 0, 2 * Math.PI); g.stroke();
  res.forEach(([a, b], i) => {
    g.fillStyle = rej.has(i) ? "#ff5c5c" : C.ra;
    g.beginPath(); g.arc(cx + a * s, cy - b * s, 3, 0, 2 * Math.PI); g.fill();
  });
  g.fillStyle = C.text;
  const x0 = h + 30;
  g.fillText(`${fit.n_used} of ${fit.n_points} points, RMS ${fit.rms_arcsec.toFixed(2)}"`, x0, 20);
  g.fillText(`terms: ${fit.terms.join(" ")}`, x0, 38);
  let y = 56;
  for (const [k, v] of Object.entries(fit.coef_arcsec).slice(0, 7)) { g.fillText(`${k} ${v.toFixed(1)}"`, x0, y); y += 16; }
  g.fillStyle = C.axis; g.fillText(`±${m.toFixed(1)}" (axis 1 →, axis 2 ↑)`, 4, h - 4);
}
