"""Plate-solve a frame with astrometry.net, and with a mount: solve-and-Sync, or centre a target.

Sources:
  FILE.fits          a frame on disk: --scale (arcsec/px) or --focal-mm with --pixel-um gives the
                     scale hint (+- --scale-tolerance), --near RA_H DEC_DEG the position hint.
  --alpaca HOST:PORT an Alpaca camera (--camera, default 1: the simulated finder) and telescope:
                     expose --exposure s, solve with the mount's pointing as the hint;
                     --sync   Sync the mount on the solved place;
                     --center RA_H DEC_DEG  seed 000 §5.4: goto, solve, Sync and goto again
                              until within --tolerance arcsec (at most --iterations corrections);
                     --model-points N  slew over N points above --min-alt deg, solve, Sync on each:
                              the bridge's pointing model learns them (docs/pointing.md);
                     --error-run N  seed 000 §5.3: N targets along Dec --error-dec from HA -3 h to
                              +3 h: absolute error (solved - commanded) and relative error (a 1'
                              offset), written to --log CSV for `python -m host.tools pointing-errors`;
                     --kx-run   seed 000 §5.2: tracking off, the RA axis stopped at HA -2, -1.5, -1 h
                              (Dec --error-dec), X and a solve at each: (dX, dt) pairs written to
                              --log CSV for `python -m host.tools kx` (eq 19).
                     --paper-run PROCEDURE  seed 000's own procedures (host/platesolve/paper_runs.py):
                              absolute   P0-6, Table 2: zenith Sync, 1 h steps in RA 0 -> 20 h and back;
                              relative   P0-7, Table 3: Sync, a 1-minute RA step with Dec clamped, solve;
                              flip       P0-8: Sync near the zenith, the same place from the other pier side;
                              kx         P0-5: K_x with tracking on, HA -2 h and +2 h (--log CSV for kx);
                              correction P0-9 (§5.4): after a goto, move by the measured error vs re-Sync
                                         and goto again;
                              --paper-iterations N runs averaged (default: absolute 3 as the paper, else 2).
Reports the centre (ICRS and topocentric apparent), the position angle of the frame's up
(deg E of N), the scale, the matched stars, the centre's uncertainty and the solve time;
a frame that does not solve prints "not solved: why" (exit status 2) and changes nothing.
Needs solve-field and an index (Debian: astrometry.net, astrometry-data-tycho2-10-19-littleendian).
"""

from __future__ import annotations

import datetime as dt
from dataclasses import asdict

from host.units import pixel_scale_arcsec


def add_arguments(p) -> None:
    p.add_argument("fits", nargs="?", help="a FITS frame to solve (or use --alpaca)")
    p.add_argument("--alpaca", help="Alpaca server HOST:PORT: expose on its camera and use its telescope")
    p.add_argument("--camera", type=int, default=1, help="Alpaca camera number (default 1: the simulated finder)")
    p.add_argument("--telescope", type=int, default=0, help="Alpaca telescope number (default 0)")
    p.add_argument("--exposure", type=float, default=5.0, help="exposure, s (default 5)")
    p.add_argument("--focal-mm", type=float, default=55.0, help="focal length, mm (default 55: the finder)")
    p.add_argument("--pixel-um", type=float, default=3.75, help="FILE: pixel size, um (default 3.75)")
    p.add_argument("--scale", type=float, help="FILE: pixel scale, arcsec/px (instead of focal length and pixel)")
    p.add_argument("--scale-tolerance", type=float, default=0.1, help="scale hint +- this fraction (default 0.1)")
    p.add_argument("--near", nargs=2, type=float, metavar=("RA_H", "DEC_DEG"), help="FILE: position hint, apparent")
    p.add_argument("--radius", type=float, default=5.0, help="position-hint search radius, deg (default 5)")
    p.add_argument("--timeout", type=float, default=30.0, help="give up after this many seconds (default 30)")
    p.add_argument("--when", help="FILE: mid-exposure UTC, ISO 8601 (default: the file's DATE-OBS)")
    p.add_argument("--sync", action="store_true", help="--alpaca: Sync the mount on the solved place")
    p.add_argument("--center", nargs=2, type=float, metavar=("RA_H", "DEC_DEG"),
                   help="--alpaca: centre this apparent place (goto, solve, Sync, goto ...)")
    p.add_argument("--tolerance", type=float, default=2.0, help="--center: done within this, arcsec (default 2)")
    p.add_argument("--iterations", type=int, default=3, help="--center: at most this many corrections (default 3)")
    p.add_argument("--model-points", type=int, metavar="N", help="--alpaca: collect N pointing-model points")
    p.add_argument("--min-alt", type=float, default=25.0, help="--model-points: lowest altitude, deg (default 25)")
    p.add_argument("--error-run", type=int, metavar="N", help="--alpaca: absolute/relative error run over N targets")
    p.add_argument("--error-dec", type=float, default=30.0, help="--error-run: declination, deg (default 30)")
    p.add_argument("--kx-run", action="store_true", help="--alpaca: K_x measurements at HA -2, -1.5, -1 h (eq 19)")
    p.add_argument("--paper-run", choices=("absolute", "relative", "flip", "kx", "correction"),
                   help="--alpaca: one of seed 000's own procedures P0-5..P0-9 (see above)")
    p.add_argument("--paper-iterations", type=int, metavar="N",
                   help="--paper-run: runs averaged (default: absolute 3, the others 2)")
    p.add_argument("--log", metavar="CSV", help="--error-run / --kx-run: write the log for pointing-errors / kx")
    p.add_argument("--solver", default="solve-field", help="solve-field command (default: from PATH)")


def run(a) -> dict:
    from host.platesolve.astrometry_net import AstrometryNet
    from host.platesolve.solver import Hint, NotSolved
    from host.wiring import WallClock
    solver = AstrometryNet(clock=WallClock(), command=a.solver)
    if (a.fits is None) == (a.alpaca is None):
        raise ValueError("give a FITS file or --alpaca HOST:PORT (one of them)")
    if a.exposure <= 0 or a.focal_mm <= 0 or a.timeout <= 0 or not 0 < a.scale_tolerance < 0.5:
        raise ValueError("--exposure, --focal-mm, --timeout must be positive; --scale-tolerance 0..0.5")
    try:
        if a.fits:
            scale = a.scale or pixel_scale_arcsec(a.pixel_um, a.focal_mm)
            when = _when(a)
            hint = Hint(scale * (1 - a.scale_tolerance), scale * (1 + a.scale_tolerance), timeout_s=a.timeout)
            if a.near:
                from host.platesolve.solver import apparent_to_icrs
                hint.ra_deg, hint.dec_deg = apparent_to_icrs(a.near[0] * 15, a.near[1], when)
                hint.radius_deg = a.radius
            return {"solution": asdict(solver.solve(a.fits, hint, when))}
        return _with_mount(a, solver)
    except NotSolved as e:
        raise ValueError(f"not solved: {e}") from None


def _when(a) -> dt.datetime:
    if a.when:
        w = dt.datetime.fromisoformat(a.when)
        return w if w.tzinfo else w.replace(tzinfo=dt.UTC)
    from astropy.io import fits
    try:
        v = fits.getheader(a.fits).get("DATE-OBS")
    except Exception:
        v = None
    if not v:
        raise ValueError(f"{a.fits}: no DATE-OBS in the header: give --when (mid-exposure UTC)")
    return dt.datetime.fromisoformat(v).replace(tzinfo=dt.UTC)


def _with_mount(a, solver) -> dict:
    from alpaca.camera import Camera
    from alpaca.telescope import Telescope

    from host.platesolve.frames import solve_camera
    from host.platesolve.workflows import center, error_run, kx_run, model_points, solve_and_sync
    cam = Camera(a.alpaca, a.camera)
    tel = Telescope(a.alpaca, a.telescope)
    cam.Connected = True
    tel.Connected = True
    kw = {"timeout_s": a.timeout, "scale_tolerance": a.scale_tolerance, "radius_deg": a.radius,
          "clock": solver.clock}
    if a.model_points:
        if not 3 <= a.model_points <= 200 or not 0 <= a.min_alt < 85:
            raise ValueError("--model-points 3..200, --min-alt 0..85 deg")
        rows = model_points(tel, cam, solver, a.focal_mm, a.exposure, a.model_points, a.min_alt, progress=print, **kw)
        import json
        return {"model_points": rows, "model": json.loads(tel.Action("skyaxis:pointing", ""))}
    if a.paper_run:
        return {"paper_run": _paper_run(a, tel, cam, solver, kw)}
    if a.kx_run:
        return {"kx_run": kx_run(tel, cam, solver, a.focal_mm, a.exposure, [-2.0, -1.5, -1.0], a.error_dec,
                                 log_path=a.log, progress=print, **kw)}
    if a.error_run:
        if not 1 <= a.error_run <= 100 or not -80 <= a.error_dec <= 85:
            raise ValueError("--error-run 1..100 targets, --error-dec -80..85 deg")
        n = a.error_run
        targets = [(-3 + 6 * (k + 0.5) / n, a.error_dec) for k in range(n)]
        return {"error_run": error_run(tel, cam, solver, a.focal_mm, a.exposure, targets, log_path=a.log,
                                       progress=print, **kw)}
    if a.center:
        rows = center(tel, cam, solver, a.center[0], a.center[1], a.focal_mm, a.exposure, a.tolerance,
                      a.iterations, progress=print, **kw)
        return {"center": rows, "within_tolerance": rows[-1]["error_arcsec"] <= a.tolerance}
    if a.sync:
        return {"solution": asdict(solve_and_sync(tel, cam, solver, a.focal_mm, a.exposure, **kw)), "synced": True}
    return {"solution": asdict(solve_camera(cam, solver, a.focal_mm, a.exposure,
                                            near=(tel.RightAscension, tel.Declination), **kw))}


def _paper_run(a, tel, cam, solver, kw) -> dict:
    from host.platesolve import paper_runs as P
    n = a.paper_iterations if a.paper_iterations is not None else (3 if a.paper_run == "absolute" else 2)
    if not 1 <= n <= 20:
        raise ValueError("--paper-iterations 1..20")
    args = (tel, cam, solver, a.focal_mm, a.exposure)
    if a.paper_run == "absolute":
        return P.absolute_run(*args, iterations=n, progress=print, **kw)
    if a.paper_run == "relative":
        return P.relative_run(*args, iterations=n, progress=print, **kw)
    if a.paper_run == "flip":
        return P.flip_run(*args, iterations=n, progress=print, **kw)
    if a.paper_run == "kx":
        return P.kx_tracking_run(*args, repeats=n, log_path=a.log, progress=print, **kw)
    return P.correction_run(*args, progress=print, **kw)


def _paper_report(r: dict) -> str:
    from host.platesolve import paper_runs as P
    from host.tools.pointing_errors import PAPER_TABLE2, PAPER_TABLE3
    proc = r["procedure"]
    if proc in ("P0-6", "P0-7"):
        paper = [v for _, v in (PAPER_TABLE2 if proc == "P0-6" else PAPER_TABLE3)]
        title = ("P0-6 absolute error (zenith Sync, 1 h steps out and back), arcsec" if proc == "P0-6" else
                 "P0-7 relative error of a 1-minute RA step, Dec clamped, arcsec")
        lines = [title, "  t (h)     " + " ".join(f"{t:>6}" for t in r["t_h"]),
                 "  measured  " + " ".join(f"{v:>6.2f}" for v in r["mean_arcsec"])]
        if list(r["t_h"]) == list(P.TABLE2_T_H if proc == "P0-6" else P.TABLE3_T_H):
            lines.append("  paper     " + " ".join(f"{v:>6}" for v in paper))
        return "\n".join(lines)
    if proc == "P0-8":
        return f"P0-8 flip error near the zenith: {r['rms_arcsec']:.1f}\" RMS over {len(r['runs'])} (paper: 2'30\")"
    if proc == "P0-5":
        lines = [f"P0-5 K_x with tracking on (board's ppr {r['ppr_board']:.3f}):"]
        lines += [f"  dX {dx:+d} pulses, dt {d:+.3f}\" -> {d / dx:.9f}\"/pulse" for dx, d in r["rows"]]
        if r["log"]:
            lines.append(f"  log {r['log']} -> python -m host.tools kx {r['log']}")
        return "\n".join(lines)
    out = [f"P0-9 correction after a goto at t = {r['t_h']:g} h, Dec {r['dec_deg']:+.1f} deg:"]
    for k, name in (("move_by_error", "move by the measured error"), ("resync_goto", "re-Sync and goto")):
        if k in r:
            out.append(f"  {name}: {r[k]['before_arcsec']:.2f}\" -> {r[k]['after_arcsec']:.2f}\"")
    return "\n".join(out)


def report(r: dict) -> str:
    if "paper_run" in r:
        return _paper_report(r["paper_run"])
    if "model_points" in r:
        ok = [x for x in r["model_points"] if x["solved"]]
        m = r["model"]
        return (f"{len(ok)} of {len(r['model_points'])} points solved and synced; the bridge's model now has "
                f"{m.get('points')} points" + (f", residual {m['fit']['rms_arcsec']:.2f}\" RMS" if m.get("fit") and
                                              "rms_arcsec" in m["fit"] else ""))
    if "kx_run" in r:
        rows = r["kx_run"]["rows"]
        lines = [f"  dX {dx:+d} pulses, dt {d:+.2f}\" -> K_x {d / dx:.7f}\"/pulse" for dx, d in rows]
        return "\n".join(["K_x measurements (seed 000 eq 19):"] + lines +
                         ([f"  log {r['kx_run']['log']} -> python -m host.tools kx {r['kx_run']['log']}"]
                          if r["kx_run"]["log"] else []))
    if "error_run" in r:
        rows = r["error_run"]["rows"]
        import math

        def rms(k):
            return math.sqrt(sum(x[k] ** 2 for x in rows) / len(rows)) if rows else float("nan")
        return (f"{len(rows)} targets: absolute error {rms('absolute_arcsec'):.2f}\" RMS, relative (1') "
                f"{rms('relative_arcsec'):.3f}\" RMS" + (f"; log {r['error_run']['log']} -> python -m host.tools "
                                                      f"pointing-errors {r['error_run']['log']}"
                                                      if r["error_run"]["log"] else ""))
    if "center" in r:
        lines = [f"  iteration {x['iteration']}: {x['error_arcsec']:.1f}\" from the target ({x['stars']} stars, "
                 f"solved in {x['solve_s']:.1f} s)" for x in r["center"]]
        return "\n".join(["centring (seed 000 §5.4):"] + lines +
                         [f"  {'within' if r['within_tolerance'] else 'NOT within'} the tolerance"])
    s = r["solution"]
    return "\n".join([
        f"solved in {s['solve_s']:.2f} s: {s['stars']} stars matched of {s['extra'].get('sources', '?')} extracted",
        f"  centre ICRS      RA {s['ra_icrs_deg'] / 15:.6f} h  Dec {s['dec_icrs_deg']:+.5f} deg",
        f"  centre apparent  RA {s['ra_app_deg'] / 15:.6f} h  Dec {s['dec_app_deg']:+.5f} deg  "
        f"(+- {s['sigma_arcsec']:.2f}\" per coordinate, residuals {s['residual_arcsec']:.2f}\" RMS)",
        f"  up at {s['pa_deg']:.3f} deg E of N (+- {s['pa_sigma_deg']:.3f}), {s['scale_arcsec']:.3f}\"/px, "
        f"parity {s['parity']}",
    ] + (["  the mount was Synced on it"] if r.get("synced") else []))
