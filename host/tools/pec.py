"""Learn the periodic-error correction (PEC) and name the part that causes each component.

Sources (docs/pec.md):
  --record FILE      a record the bridge wrote while guiding (Alpaca action
                     skyaxis:pec.record start ... stop, then 'save FILE'): every RA
                     guide pulse and the board's motor coordinate M at every poll;
  --phd2-log LOG     a PHD2 guide log: the unguided RA path (offsets plus every
                     correction), in arcsec of axis (/cos Dec).  With --record as
                     well, the log's frames are placed on the record's motor
                     coordinate (--phd2-utc-offset: hours to add to the log's
                     local time for UTC) and the model can be loaded; a log alone
                     gives the diagnosis (periods, amplitudes, parts) only;
The same on the simulated mount, with its unguided error before and after:
python -m sim.scenarios pec.

Parts: the worm and the motor from the RA profile (worm_ratio, gearbox_ratio; the
record carries them), plus --parts name:turns_per_axis_turn.  Periods are reported
in pulses of the motor coordinate and in seconds at the tracking rate; amplitudes in
arcsec of axis.  --save writes the model (load it with the Alpaca action
skyaxis:pec.load or the bridge's --pec-model); --plot-dir writes PNGs.
"""

from __future__ import annotations

import datetime as dt
import math
import os
from fractions import Fraction

import numpy as np

from host.pec.learn import describe, learn
from host.pec.model import PecModel
from host.pec.parts import chain_parts
from host.pec.record import Recorder


def add_arguments(p) -> None:
    p.add_argument("--record", help="PEC record CSV written by the bridge (skyaxis:pec.record save FILE)")
    p.add_argument("--phd2-log", help="PHD2 guide log (PHD2_GuideLog_*.txt)")
    p.add_argument("--section", type=int, help="PHD2 log: the guiding section to use (1 = first; default the longest)")
    p.add_argument("--dec", type=float, help="PHD2 log: declination of the guide star, deg (default: the log's header)")
    p.add_argument("--phd2-utc-offset", type=float,
                   help="PHD2 log: hours to add to the log's local time for UTC (default: this computer's zone)")
    p.add_argument("--parts", default="", help="extra rotating parts, name:turns_per_axis_turn, comma separated")
    p.add_argument(
        "--worm-ratio", type=int, help="the mount's worm ratio (default: the record's, else the MTM-500's 338)"
    )
    p.add_argument("--gearbox-ratio", type=int, help="the motor-to-worm reduction (default: the record's, else 10)")
    p.add_argument("--harmonics", type=int, default=3, help="harmonics fitted per declared part (default 3)")
    p.add_argument("--save", help="write the learned model (JSON) here")
    p.add_argument("--bridge", metavar="HOST:PORT",
                   help="send the saved model to a running bridge (Alpaca action skyaxis:pec.load), which loads "
                        "it into the board and plays it; needs --save")
    p.add_argument("--plot-dir", help="write the record/model and before/after plots (PNG) here")


def _profile_parts(meta: dict, extra: str):
    prof = {"worm_ratio": int(meta.get("worm_ratio", 338)), "gearbox_ratio": int(meta.get("gearbox_ratio", 10))}
    return chain_parts(prof, extra)


def _default_meta() -> dict:
    import profiles
    from axis.config import AxisConfig

    import host  # noqa: F401  (firmware/ on sys.path)
    cfg = AxisConfig(profiles.RA_DEFAULT, "ra")
    p = profiles.RA_DEFAULT
    return {"ppr": str(Fraction(cfg.ppr_num, cfg.ppr_den)), "worm_ratio": p["worm_ratio"],
            "gearbox_ratio": p["gearbox_ratio"], "track_hz": cfg.track_hz}


def _phd2_series(a, meta, rec):
    from host.tools.guidelog import guided_rows, unguided
    from host.tools.phd2log import number, parse
    with open(a.phd2_log, encoding="utf-8", errors="replace") as f:
        logs = parse(f.read())
    secs = [s for lg in logs for s in lg.sections]
    if not secs:
        raise ValueError(f"{a.phd2_log}: no guiding section")
    if a.section is not None:
        if not 1 <= a.section <= len(secs):
            raise ValueError(f"section {a.section} not found: the log has {len(secs)} sections")
        sec = secs[a.section - 1]
    else:
        sec = max(secs, key=lambda s: (s.rows[-1].time_s - s.rows[0].time_s) if s.rows else 0)
    rows = guided_rows(sec)
    if len(rows) < 30:
        raise ValueError(f"the guiding section has {len(rows)} usable frames: too few")
    scale = sec.pixel_scale
    if not scale:
        raise ValueError("the log gives no pixel scale: cannot convert pixels to arcsec")
    dec = a.dec if a.dec is not None else number(sec.header.get("Dec", ""))
    if dec is None:
        raise ValueError("the log gives no declination: pass --dec")
    if abs(dec) > 85:
        raise ValueError(f"Dec {dec:.1f} deg: too near the pole to convert RA offsets to axis angle")
    rates, _, u_ra, _ = unguided(sec, rows)
    if not rates["ra"]:
        raise ValueError("the log gives neither an RA guide speed nor a calibration rate")
    t = np.array([r.time_s for r in rows])
    ppr = Fraction(meta["ppr"])
    k = float(ppr) / 1296000.0
    y = u_ra * scale / math.cos(math.radians(dec)) * k          # the correction, pulses
    info = {"phd2_section_started": sec.started, "dec_deg": dec, "pixel_scale": scale}
    if rec is None:
        m = t * float(meta["track_hz"])                           # phases from the log's start only
        return t, m, y, info, False
    try:
        local = dt.datetime.strptime(sec.started.strip(), "%Y-%m-%d %H:%M:%S")
    except ValueError:
        raise ValueError(f"cannot read the section's start time {sec.started!r}") from None
    off_h = a.phd2_utc_offset
    if off_h is None:
        off_h = -(local.astimezone().utcoffset().total_seconds() / 3600)   # this zone on the log's date
    t0 = (local.replace(tzinfo=dt.UTC) + dt.timedelta(hours=off_h)).timestamp()
    rt = np.array([s[0] for s in rec.samples])
    rm = np.array([s[1] for s in rec.samples], dtype=float)
    tu = t0 + t
    inside = (tu >= rt[0]) & (tu <= rt[-1])
    if inside.sum() < 30:
        raise ValueError(f"the log's frames ({dt.datetime.fromtimestamp(tu[0], dt.UTC):%H:%M:%S}.. UTC) "
                         "do not overlap the record's samples: check --phd2-utc-offset")
    info["frames_on_record"] = int(inside.sum())
    return t[inside], np.interp(tu[inside], rt, rm), y[inside], info, True


def run(a) -> dict:
    if not (a.record or a.phd2_log):
        raise ValueError("give a source: --record FILE, --phd2-log LOG or both")
    rec = Recorder.load(a.record) if a.record else None
    meta = dict(_default_meta(), **(rec.meta if rec else {}))
    for k in ("worm_ratio", "gearbox_ratio"):
        v = getattr(a, k)
        if v is not None:
            if not 1 <= v <= 100000:
                raise ValueError(f"--{k.replace('_', '-')} {v} out of range 1..100000")
            meta[k] = v
    if a.phd2_log:
        t, m, y, info, anchored = _phd2_series(a, meta, rec)
        source = "PHD2 guide log" + (" on the bridge's record" if anchored else "")
    else:
        t, m, y = rec.series()
        info, anchored, source = {}, True, "bridge record (guide pulses)"
    ppr = Fraction(meta["ppr"])
    parts = _profile_parts(meta, a.parts)
    got = learn(t, m, y, parts, ppr, harmonics=a.harmonics)
    model = PecModel.from_learned("ra", ppr, float(meta["track_hz"]), got, source=source, **info)
    out = summary(model, got, parts)
    out["anchored"] = anchored
    if a.save:
        if not anchored:
            raise ValueError("a PHD2 log alone does not tie the phases to the motor coordinate: add the "
                             "bridge's --record of the same night to save a loadable model")
        model.save(a.save)
        out["saved"] = a.save
    if a.bridge:
        out["bridge"] = _send_to_bridge(a, a.save)
    if a.plot_dir:
        from host.pec.plot import plot_record
        os.makedirs(a.plot_dir, exist_ok=True)
        out["plots"] = [plot_record(t, m, y, model, os.path.join(a.plot_dir, "pec_record.png"))]
    return out


def _send_to_bridge(a, path) -> dict:
    if not path:
        raise ValueError("--bridge needs --save PATH: the bridge loads the model from that file")
    import json

    from alpaca.exceptions import AlpacaRequestException, DriverException
    from alpaca.telescope import Telescope
    host, _, port = a.bridge.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"--bridge {a.bridge!r}: expected HOST:PORT, e.g. 127.0.0.1:11111")
    try:
        r = json.loads(Telescope(f"{host}:{port}", 0).Action("skyaxis:pec.load", os.path.abspath(path)))
    except (DriverException, AlpacaRequestException, OSError) as e:
        raise ValueError(f"the bridge at {a.bridge} did not load the model: {e}") from None
    except Exception as e:                      # alpyca raises its own classes for ASCOM errors
        raise ValueError(f"the bridge at {a.bridge} refused the model: {e}") from None
    return {"playing": r.get("playing"), "components": len((r.get("model") or {}).get("components", []))}


def summary(model, got, parts) -> dict:
    k = model.arcsec_per_pulse
    return {"source": model.info.get("source"), "samples": got.samples, "rejected": got.rejected,
            "span_s": got.span_s, "drift_arcsec_s": got.drift_pulses_s * k,
            "pe_rms_arcsec": got.rms_in_pulses * k, "left_rms_arcsec": got.rms_out_pulses * k,
            "warnings": got.warnings,
            "components": [describe(x, parts, model.ppr, model.track_hz, k, got.span_pulses)
                           for x in model.components]}


def report(r: dict) -> str:
    lines = [f"PEC from {r['source']}: {r['samples']} samples over {r['span_s']:.0f} s "
             f"({r['rejected']} rejected as outliers)",
             f"  periodic error the guider corrected  {r['pe_rms_arcsec']:.3f}\" RMS; "
             f"left after the model {r['left_rms_arcsec']:.3f}\" RMS; drift {r['drift_arcsec_s']:+.4f}\"/s"]
    lines.append("  part       harm   period s      pulses  ampl \"  sigma \"   phase")
    for c in r["components"]:
        per_s = f"{c['period_s']:.2f}" if c.get("period_s") else "-"
        lines.append(f"  {c['part']:<10}{c['harmonic']:>5}{per_s:>11}{c['period_pulses']:>12.1f}"
                     f"{c['amplitude_arcsec']:>9.3f}{c['sigma_arcsec']:>9.3f}{c['phase_deg']:>7.0f}°")
        if c["part"] == "unknown":
            n = c["nearest"]
            lines.append(f"  {'':<10}  no declared part turns with this period: nearest {n['part']} x{n['harmonic']} "
                         f"({n['period_pulses']:.0f} pulses, ratio {n['ratio']:.3f}); declare the part with "
                         "--parts to name it")
    if "unguided_before_rms_arcsec" in r:
        lines.append(f"  unguided tracking, periodic part: {r['unguided_before_rms_arcsec']:.3f}\" RMS without PEC, "
                     f"{r['unguided_after_rms_arcsec']:.3f}\" RMS with it (after {r['guided_cycles']:g} worm periods "
                     "of guiding)")
    if r.get("anchored") is False:
        lines.append("  phases are relative to the log's start: a diagnosis, not a loadable model "
                     "(add --record from the bridge)")
    for w in r.get("warnings", []):
        lines.append(f"  warning: {w}")
    for k in ("saved",):
        if k in r:
            lines.append(f"  model written to {r[k]}")
    if "bridge" in r:
        lines.append(f"  loaded into the board through the bridge: {r['bridge']['components']} terms, "
                     f"playing {r['bridge']['playing']}")
    for p in r.get("plots", []):
        lines.append(f"  plot: {p}")
    return "\n".join(lines)
