// The console page: live frames from /console/events, controls sent to the Alpaca telescope
// itself (so every refusal and its message is the Alpaca face's own), panels refreshed from the
// skyaxis actions.  window.skyaxis exposes the page's state for tests and for the curious.
import { finderChart, timeSeries, pePlot, residualPlot } from "./charts.js";

const $ = id => document.getElementById(id);
const state = window.skyaxis = { events: 0, last: null, rateHz: 0, webgl: false, view: null, messages: [],
                                 stars: [], path: null, pec: null, pointing: null,
                                 recent: [] };   // the last 300 frames as they came (what the page was shown)

function hms(h, signed = false) {
  const s = h < 0 ? "-" : (signed ? "+" : ""), t = Math.round(Math.abs(h) * 36000) / 10;
  return `${s}${String(Math.floor(t / 3600)).padStart(2, "0")}h${String(Math.floor(t % 3600 / 60)).padStart(2, "0")}m` +
         `${(t % 60).toFixed(1).padStart(4, "0")}s`;
}
function dms(d) {
  const s = d < 0 ? "-" : "+", t = Math.round(Math.abs(d) * 3600);
  return `${s}${String(Math.floor(t / 3600)).padStart(2, "0")}°${String(Math.floor(t % 3600 / 60)).padStart(2, "0")}'` +
         `${String(t % 60).padStart(2, "0")}"`;
}

// ---- Alpaca ----

class AlpacaError extends Error {
  constructor(message, number) { super(message); this.number = number; }
}
let ctid = 1;
async function alpaca(method, member, params = {}) {
  const body = new URLSearchParams({ ...params, ClientID: 7301, ClientTransactionID: ctid++ });
  const url = `${state.cfg.telescope}/${member}`;
  const r = method === "GET" ? await fetch(`${url}?${body}`)
    : await fetch(url, { method: "PUT", body, headers: { "Content-Type": "application/x-www-form-urlencoded" } });
  if (r.status !== 200) throw new AlpacaError(await r.text(), `HTTP ${r.status}`);
  const j = await r.json();
  if (j.ErrorNumber) throw new AlpacaError(j.ErrorMessage, "0x" + j.ErrorNumber.toString(16).toUpperCase());
  return j.Value;
}

function say(text, ok = true) {
  const m = $("message");
  m.textContent = text;
  m.className = ok ? "ok" : "error";
  state.messages.push({ text, ok });
}

async function act(what, fn) {
  try {
    const r = await fn();
    if (r !== undefined) say(r);
  } catch (e) {
    say(`${what}: ${e.message}${e.number !== undefined ? ` (${e.number})` : ""}`, false);
  }
}

async function resolveTarget() {
  const q = $("target-input").value, eq = $("equinox").value;
  const r = await fetch(`/console/api/resolve?${new URLSearchParams({ q, equinox: eq })}`);
  const j = await r.json();
  if (j.error) throw new AlpacaError(j.error);
  return j;
}

function wireControls() {
  $("btn-connect").onclick = () => act("Connect", async () => {
    const on = !(state.last && state.last.connected);
    await alpaca("PUT", "connected", { Connected: on ? "True" : "False" });
    return on ? "connected" : "disconnected";
  });
  $("btn-goto").onclick = () => act("Goto", async () => {
    const t = await resolveTarget();
    const f = state.last;
    if (f && f.connected && !f.parked && !f.tracking) await alpaca("PUT", "tracking", { Tracking: "True" });
    await alpaca("PUT", "slewtocoordinatesasync", { RightAscension: t.ra_h, Declination: t.dec_deg });
    return `slewing to ${t.name}: RA ${hms(t.ra_h)} Dec ${dms(t.dec_deg)} (of date)`;
  });
  $("btn-sync").onclick = () => act("Sync", async () => {
    const t = await resolveTarget();
    await alpaca("PUT", "synctocoordinates", { RightAscension: t.ra_h, Declination: t.dec_deg });
    return `synced on ${t.name}`;
  });
  $("btn-abort").onclick = () => act("Abort", async () => { await alpaca("PUT", "abortslew"); return "slew aborted"; });
  $("btn-park").onclick = () => act("Park", async () => { await alpaca("PUT", "park"); return "parking"; });
  $("btn-unpark").onclick = () => act("Unpark", async () => { await alpaca("PUT", "unpark"); return "unparked"; });
  // what was asked is read before the request: a live frame may reset the control meanwhile
  // (it shows the mount's state, which changes only when the mount has taken the command)
  $("tracking").onchange = e => {
    const on = e.target.checked;
    act("Tracking", async () => {
      await alpaca("PUT", "tracking", { Tracking: on ? "True" : "False" });
      return `tracking ${on ? "on" : "off"}`;
    });
  };
  $("track-rate").onchange = e => {
    const rate = e.target.value, name = e.target.selectedOptions[0].text;
    act("TrackingRate", async () => {
      await alpaca("PUT", "trackingrate", { TrackingRate: rate });
      return `tracking rate ${name}`;
    });
  };
  $("pad-rate").onchange = e => {
    const rate = e.target.value;
    act("hand-pad rate", async () => {
      await alpaca("PUT", "action", { Action: "skyaxis:padrate", Parameters: rate });
      return `hand-pad rate ${rate}`;
    });
  };
  for (const b of document.querySelectorAll("button.guide")) {
    b.onclick = () => act("PulseGuide", async () => {
      await alpaca("PUT", "pulseguide", { Direction: b.dataset.dir, Duration: $("guide-ms").value });
      return `guide pulse ${b.textContent} ${$("guide-ms").value} ms`;
    });
  }
  $("fov").onchange = () => draw();
}

// ---- live frames ----

const history = { err1: [], err2: [], pulse1: [], pulse2: [] };
let lastGuide = null, arrivals = [];

function onFrame(f) {
  state.events++;
  state.recent.push(f);
  if (state.recent.length > 300) state.recent.shift();
  const now = performance.now();
  arrivals.push(now);
  while (arrivals.length && now - arrivals[0] > 2000) arrivals.shift();
  if (!state.firstAt) state.firstAt = now;
  // frames that arrived in the last 2 s (a burst at page load does not count as a rate)
  state.rateHz = now - state.firstAt >= 2000 ? arrivals.length / 2 : 0;
  $("stream-rate").textContent = `${state.rateHz.toFixed(1)} Hz`;
  $("link").textContent = f.connected ? "connected" : (f.error || "not connected: press Connect");
  $("link").className = f.connected ? "ok" : "bad";
  $("btn-connect").textContent = f.connected ? "Disconnect" : "Connect";
  state.last = f;
  if (!f.connected) return;
  $("utc").textContent = f.utc.slice(0, 19).replace("T", " ") + " UTC";
  $("pos-ra").textContent = hms(f.ra_h);
  $("pos-dec").textContent = dms(f.dec_deg);
  $("pos-ha").textContent = hms(f.ha_h, true);
  $("pos-lst").textContent = hms(f.lst_h);
  $("pos-alt").textContent = dms(f.alt_deg);
  $("pos-az").textContent = f.az_deg.toFixed(3) + "°";
  $("pos-side").textContent = f.mount_type === "altaz" ? "(alt-az)" : f.pier_side;
  $("pos-offset").textContent = f.time_offset_ms == null ? "not measured" :
    `${f.time_offset_ms >= 0 ? "+" : ""}${f.time_offset_ms.toFixed(2)} ± ${f.time_uncertainty_ms.toFixed(2)} ms`;
  $("target").textContent = f.target ? `RA ${hms(f.target.ra_h)} Dec ${dms(f.target.dec_deg)}` +
    (f.moving_object ? ` · following ${f.moving_object}` : "") : "–";
  const names = f.mount_type === "altaz" ? ["Az axis", "Alt axis"] : ["HA axis", "Dec axis"];
  f.axes.forEach((a, i) => {
    $(`axis${i + 1}-name`).textContent = names[i];
    $(`mode-${i + 1}`).textContent = a.mode + (a.reason ? ` (${a.reason})` : "") + (a.guiding ? " · guiding" : "");
    $(`mode-${i + 1}`).className = ["fault", "limit"].includes(a.mode) ? "bad" : "";
    // the Dec axis's angle within +-180 deg (the board counts it on from its zero: -280 is +80);
    // the azimuth axis's is shown as it is: beyond 360 deg it tells the cable wrap
    const ang = i === 1 ? ((a.angle_deg + 180) % 360 + 360) % 360 - 180 : a.angle_deg;
    $(`angle-${i + 1}`).textContent = `${ang.toFixed(4)}° · X ${a.x}`;
  });
  $("state").textContent = [f.slewing ? "slewing" : "", f.tracking ? "tracking" : "not tracking",
    f.parked ? "parked" : "", f.at_home ? "at home" : "", f.pec_playing ? "PEC playing" : "",
    f.hand_pad && f.hand_pad.moving ? "hand pad moving" : "", f.hand_pad && f.hand_pad.st4_guiding ? "ST-4 guiding" : "",
    f.hand_pad && f.hand_pad.rate ? `hand pad: ${f.hand_pad.rate} rate` : ""].filter(Boolean).join(" · ");
  $("tracking").checked = f.tracking;
  $("track-rate").value = String(f.tracking_rate);
  if (f.hand_pad && f.hand_pad.rate && document.activeElement !== $("pad-rate")) $("pad-rate").value = f.hand_pad.rate;
  $("faults").innerHTML = "";
  for (const x of f.faults) { const li = document.createElement("li"); li.textContent = x; $("faults").appendChild(li); }
  // guide graph: following error X_t - X of each axis, and the guide displacement each frame
  const t = f.t;
  // (while slewing X_t - X is the distance still to go, not an error: the line breaks there)
  history.err1.push([t, f.axes[0].mode === "tracking" ? f.axes[0].error_arcsec : null]);
  history.err2.push([t, f.axes[1].mode === "tracking" ? f.axes[1].error_arcsec : null]);
  if (lastGuide) {
    history.pulse1.push([t, f.guide.ra_arcsec - lastGuide.ra_arcsec]);
    history.pulse2.push([t, f.guide.dec_arcsec - lastGuide.dec_arcsec]);
  }
  lastGuide = f.guide;
  for (const k in history) while (history[k].length && t - history[k][0][0] > 300) history[k].shift();
  if (state.view) state.view.update(f);
  draw();
}

function draw() {
  const f = state.last;
  finderChart($("chart"), f, state.stars, state.path, Number($("fov").value));
  const n = f && f.mount_type === "altaz" ? ["Az", "Alt"] : ["RA", "Dec"];
  timeSeries($("guide-graph"), [
    { label: `${n[0]} error`, color: "#7fb2ff", points: history.err1 },
    { label: `${n[1]} error`, color: "#ff9f43", points: history.err2 },
    { label: `${n[0]} pulses`, color: "#4d7fc4", points: history.pulse1, bars: true },
    { label: `${n[1]} pulses`, color: "#c47a33", points: history.pulse2, bars: true }], 120, "arcsec");
}

async function panels() {
  const f = state.last;
  if (f && f.connected) {
    try {
      state.pec = JSON.parse(await alpaca("PUT", "action", { Action: "skyaxis:pec", Parameters: "" }));
      state.pointing = JSON.parse(await alpaca("PUT", "action", { Action: "skyaxis:pointing", Parameters: "" }));
      const e = await (await fetch("/console/api/ephemeris")).json();
      state.path = e.path && e.path.length ? e.path : null;
      if (state.view) state.view.setPath(state.path);
    } catch (e) { /* shown on the next press; the stream says what the mount does */ }
  } else state.pec = state.pointing = null;
  pePlot($("pe-graph"), state.pec);
  residualPlot($("residuals"), state.pointing);
}

// A client the bridge lets only watch (host/access.py): every control disabled, with the rule that
// says why - the bridge refuses the commands anyway, this only spares the user the refusals.
function watchOnly(access) {
  if (!access || access.control) return;
  for (const el of document.querySelectorAll("#controls button, #controls input, #controls select, #btn-connect"))
    el.disabled = true;
  document.body.classList.add("watch-only");
  $("message").className = "error";
  $("message").textContent = `watch only: ${access.why}`;
}

async function main() {
  state.cfg = await (await fetch("/console/api/config")).json();
  state.stars = (await (await fetch("/console/api/stars?mag=5")).json()).stars;
  wireControls();
  watchOnly(state.cfg.access);
  try {
    const { MountView } = await import("./mount3d.js");
    state.view = new MountView($("view3d"), state.cfg, state.stars);
    state.webgl = true;
  } catch (e) {
    $("view3d").innerHTML = `<div class="note">3D view unavailable here (${e.message}); everything else works.</div>`;
  }
  const es = new EventSource("/console/events");
  es.onmessage = ev => onFrame(JSON.parse(ev.data));
  es.onerror = () => { $("link").textContent = "stream lost: retrying"; $("link").className = "bad"; };
  panels();
  setInterval(panels, 5000);
}

main();
