"""PHD2 guide-log analysis: RMS, unguided drift, drift rate Q (eq 18), periodic error and its part.

Reads a PHD2 guide log (any number of logs appended in one file) and reports
for every guiding section: duration (s), RA and Dec RMS (standard deviation, as PHD2 reports it) of the raw star
offsets in px and arcsec, the *unguided* drift reconstructed from the
offsets plus every guide pulse applied (pulse ms x guide rate; when the log
says the guide speed is "Unknown", the calibration rates xRate/yRate in px/s
are used), the drift rate Q (px over the section, for seed 000 eq 18, and
arcsec/s), and the periodic error's period (s) and amplitude (arcsec) from a
Lomb-Scargle periodogram of the detrended RA drift, matched to the rotating
part of a gear chain whose period is nearest (--parts; default: the MTM-500
chain at the sidereal rate).  --plot-dir writes, per section, the guide graph,
the reconstructed drift and the periodogram as PNG files.
"""

from __future__ import annotations

import math
import os

import numpy as np

from host.tools.phd2log import parse
from host.units import SIDEREAL_DAY_S

PART_TOLERANCE = 0.10


def add_arguments(p) -> None:
    p.add_argument("log", help="PHD2 guide log (PHD2_GuideLog_*.txt)")
    p.add_argument("--section", type=int, help="analyse only this guiding section (1 = first)")
    p.add_argument("--min-duration", type=float, default=60.0,
                   help="skip sections shorter than this, s (default 60; they carry no periodic error)")
    p.add_argument("--parts", default="worm:338,motor:3380",
                   help="rotating parts as name:turns_per_axis_rev, comma separated "
                        "(default the MTM-500 chain: worm 338, motor 3380 turns per axis turn)")
    p.add_argument("--plot-dir", help="write guide graph, drift and periodogram PNGs here")
    p.add_argument("--part-tolerance", type=float, default=PART_TOLERANCE,
                   help="name a part only if the periodic error's period is within this fraction of its "
                        "period or a harmonic's (default 0.10: 10 %%)")


def parse_parts(spec: str) -> list[tuple[str, float]]:
    out = []
    for item in spec.split(","):
        name, _, turns = item.partition(":")
        try:
            t = float(turns)
        except ValueError:
            raise ValueError(f"--parts: {item!r} is not name:turns_per_axis_rev") from None
        if t <= 0:
            raise ValueError(f"--parts: {name} must turn a positive number of times per axis turn")
        out.append((name.strip(), t))
    return out


def lomb_scargle(t: np.ndarray, y: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """Amplitude spectrum (same unit as y) of unevenly sampled data, by least squares per period."""
    amps = np.empty(len(periods))
    for i, p in enumerate(periods):
        w = 2 * math.pi / p
        A = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
        c, *_ = np.linalg.lstsq(A, y, rcond=None)
        amps[i] = math.hypot(c[0], c[1])
    return amps


def guided_rows(sec) -> list:
    return [r for r in sec.rows if not r.dropped and r.ra_raw_px is not None and r.dec_raw_px is not None]


def unguided(sec, rows):
    """Guide rates (px/s) and their source, and the unguided RA/Dec paths (px) at each row.

    The rates are the logged guide speeds if known, else the calibration rates.  The
    unguided path is the offset plus every correction sent before the frame (PHD2 signs:
    W and N pulses move the RA/Dec offsets by -rate*t and +rate*t respectively)."""
    scale = sec.pixel_scale or float("nan")
    rates, sources = {}, {}
    for axis in ("ra", "dec"):
        sp = sec.guide_speed_arcsec_s(axis)
        rates[axis] = (sp / scale) if sp else sec.rate_px_s(axis)
        sources[axis] = "guide speed" if sp else "calibration rate"
    corr_ra = np.zeros(len(rows))
    corr_dec = np.zeros(len(rows))
    acc_ra = acc_dec = 0.0
    for i, r in enumerate(rows):
        corr_ra[i], corr_dec[i] = acc_ra, acc_dec
        if rates["ra"] and r.ra_ms:
            acc_ra += (1 if r.ra_dir == "W" else -1) * rates["ra"] * r.ra_ms / 1000
        if rates["dec"] and r.dec_ms:
            acc_dec += (-1 if r.dec_dir == "N" else 1) * rates["dec"] * r.dec_ms / 1000
    ra = np.array([r.ra_raw_px for r in rows])
    dec = np.array([r.dec_raw_px for r in rows])
    return rates, sources, ra + corr_ra, dec + corr_dec


def analyse_section(sec, parts, index: int, tolerance: float = PART_TOLERANCE) -> dict:
    rows = guided_rows(sec)
    scale = sec.pixel_scale or float("nan")
    out = {"section": index, "started": sec.started, "ended": sec.ended, "frames": len(sec.rows),
           "dropped": sum(r.dropped for r in sec.rows),
           "drop_reasons": sorted({r.drop_reason for r in sec.rows if r.dropped and r.drop_reason}),
           "info": [t for _, t in sec.info], "truncated": sec.truncated, "pixel_scale": scale}
    if len(rows) < 2:
        out["duration_s"] = 0.0
        return out
    t = np.array([r.time_s for r in rows])
    ra = np.array([r.ra_raw_px for r in rows])
    dec = np.array([r.dec_raw_px for r in rows])
    out["duration_s"] = float(t[-1] - t[0])
    # RMS as PHD2 reports it (its guiding statistics): the standard deviation about the mean;
    # the RMS about zero is kept beside it (the two differ by any mean offset of the star)
    out["ra_rms_px"], out["dec_rms_px"] = float(np.std(ra)), float(np.std(dec))
    out["ra_rms0_px"], out["dec_rms0_px"] = float(np.sqrt(np.mean(ra ** 2))), float(np.sqrt(np.mean(dec ** 2)))
    out["ra_rms_arcsec"], out["dec_rms_arcsec"] = out["ra_rms_px"] * scale, out["dec_rms_px"] * scale
    rates, sources, u_ra, u_dec = unguided(sec, rows)
    for axis in ("ra", "dec"):
        out[f"{axis}_guide_rate_px_s"] = rates[axis]
        out[f"{axis}_rate_source"] = sources[axis]
    for axis, u in (("ra", u_ra), ("dec", u_dec)):
        slope, icept = np.polyfit(t, u, 1)
        out[f"{axis}_drift_px_s"] = float(slope)
        out[f"{axis}_drift_arcsec_s"] = float(slope * scale)
        out[f"Q_{axis}_px"] = float(slope * out["duration_s"])      # eq (18): drift over the run
    # periodic error of the RA drift
    if out["duration_s"] >= 120:
        det = u_ra - np.polyval(np.polyfit(t, u_ra, 1), t)
        periods = np.geomspace(10, out["duration_s"] / 2, 400)
        amps = lomb_scargle(t - t[0], det, periods)
        k = int(np.argmax(amps))
        p_best = float(periods[k])
        # refine around the peak
        fine = np.linspace(periods[max(0, k - 2)], periods[min(len(periods) - 1, k + 2)], 81)
        fa = lomb_scargle(t - t[0], det, fine)
        p_best = float(fine[int(np.argmax(fa))])
        out["pe_period_s"] = p_best
        out["pe_amplitude_arcsec"] = float(fa.max() * scale)
        cand = []
        for name, turns in parts:
            period = SIDEREAL_DAY_S / turns
            for h in (1, 2, 3):
                cand.append((abs(math.log(p_best / (period / h))), name, h, period / h))
        err, name, h, per = min(cand)
        mismatch = math.exp(err) - 1
        # a part is named only within the tolerance: a 55 s error is no worm 49 % away
        out["pe_part"] = {"part": name if mismatch <= tolerance else None, "harmonic": h, "part_period_s": per,
                          "mismatch": mismatch, "nearest": name, "tolerance": tolerance}
        out["_series"] = (t, ra, dec, u_ra, u_dec, periods, amps)
        # the drift fitted together with the periodic term: a straight line alone over a
        # non-whole number of periods is pulled by the periodic error
        w = 2 * math.pi / p_best
        A = np.column_stack([t, np.ones_like(t), np.sin(w * t), np.cos(w * t)])
        c, *_ = np.linalg.lstsq(A, u_ra, rcond=None)
        out["ra_drift_px_s"] = float(c[0])
        out["ra_drift_arcsec_s"] = float(c[0] * scale)
        out["Q_ra_px"] = float(c[0] * out["duration_s"])
    else:
        out["_series"] = (t, ra, dec, u_ra, u_dec, None, None)
    return out


def run(a) -> dict:
    with open(a.log, encoding="utf-8", errors="replace") as f:
        logs = parse(f.read())
    parts = parse_parts(a.parts)
    sections = [s for lg in logs for s in lg.sections]
    if not sections:
        raise ValueError(f"{a.log}: no guiding section found")
    results = []
    for i, s in enumerate(sections, start=1):
        if a.section is not None and i != a.section:
            continue
        r = analyse_section(s, parts, i, a.part_tolerance)
        if a.section is None and r["duration_s"] < a.min_duration:
            continue
        if a.plot_dir:
            r["plots"] = plot(r, a.plot_dir)
        r.pop("_series", None)
        results.append(r)
    if a.section is not None and not results:
        raise ValueError(f"section {a.section} not found: the log has {len(sections)} sections")
    return {"logs": [{"version": lg.version, "enabled_at": lg.enabled_at, "sections": len(lg.sections),
                      "calibrations": len(lg.calibrations)} for lg in logs],
            "sections": results}


def plot(r: dict, directory: str) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(directory, exist_ok=True)
    t, ra, dec, u_ra, u_dec, periods, amps = r["_series"]
    sc = r["pixel_scale"]
    files = []
    fig, ax = plt.subplots(figsize=(10, 3.8))
    ax.plot(t, ra * sc, lw=0.7, label=f"RA (RMS {r['ra_rms_arcsec']:.2f}\")")
    ax.plot(t, dec * sc, lw=0.7, label=f"Dec (RMS {r['dec_rms_arcsec']:.2f}\")")
    ax.set(xlabel="time, s", ylabel="offset, arcsec", title=f"guide graph, section {r['section']} ({r['started']})")
    ax.legend()
    ax.grid(alpha=0.3)
    files.append(_save(fig, directory, f"section{r['section']:02d}_guide.png"))
    fig, ax = plt.subplots(figsize=(10, 3.8))
    ax.plot(t, u_ra * sc, lw=0.8, label=f"RA unguided ({r['ra_drift_arcsec_s']:+.4f}\"/s)")
    ax.plot(t, u_dec * sc, lw=0.8, label=f"Dec unguided ({r['dec_drift_arcsec_s']:+.4f}\"/s)")
    ax.set(xlabel="time, s", ylabel="reconstructed drift, arcsec", title="offsets + applied guide corrections")
    ax.legend()
    ax.grid(alpha=0.3)
    files.append(_save(fig, directory, f"section{r['section']:02d}_drift.png"))
    if periods is not None:
        fig, ax = plt.subplots(figsize=(10, 3.8))
        ax.semilogx(periods, amps * sc)
        ax.axvline(
            r["pe_period_s"],
            color="r",
            ls="--",
            label=f"{r['pe_period_s']:.1f} s, "
            f'{r["pe_amplitude_arcsec"]:.2f}" ({r["pe_part"]["part"] or "no known part"} x{r["pe_part"]["harmonic"]})',
        )
        ax.set(xlabel="period, s", ylabel="amplitude, arcsec", title="periodogram of the detrended RA drift")
        ax.legend()
        ax.grid(alpha=0.3, which="both")
        files.append(_save(fig, directory, f"section{r['section']:02d}_periodogram.png"))
    return files


def _save(fig, directory, name):
    import matplotlib.pyplot as plt
    path = os.path.join(directory, name)
    fig.tight_layout()
    fig.savefig(path, dpi=85)
    plt.close(fig)
    return path


def report(r: dict) -> str:
    lines = []
    for lg in r["logs"]:
        lines.append(f"log {lg['enabled_at'] or '(no date)'}: PHD2 {lg['version']}, {lg['sections']} guiding "
                     f"sections, {lg['calibrations']} calibrations")
    for s in r["sections"]:
        lines.append(f"section {s['section']} {s['started']} .. {s['ended'] or '(no end: log cut off)'}: "
                     f"{s['duration_s']:.0f} s, {s['frames']} frames ({s['dropped']} dropped"
                     + (f": {', '.join(s['drop_reasons'])}" if s["drop_reasons"] else "") + ")")
        if "ra_rms_px" not in s:
            continue
        lines.append(f"   RMS RA {s['ra_rms_px']:.3f} px = {s['ra_rms_arcsec']:.2f}\", Dec {s['dec_rms_px']:.3f} px "
                     f"= {s['dec_rms_arcsec']:.2f}\" (at {s['pixel_scale']}\"/px)")
        lines.append(f"   unguided drift RA {s['ra_drift_arcsec_s']:+.4f}\"/s, Dec {s['dec_drift_arcsec_s']:+.4f}\"/s; "
                     f"Q (eq 18) RA {s['Q_ra_px']:+.2f} px, Dec {s['Q_dec_px']:+.2f} px over the section "
                     f"(guide rates from the {s['ra_rate_source']})")
        if "pe_period_s" in s:
            p = s["pe_part"]
            if p["part"] is not None:
                lines.append(
                    f'   periodic error {s["pe_amplitude_arcsec"]:.2f}" at {s["pe_period_s"]:.1f} s: part '
                    f"{p['part']} (x{p['harmonic']}, {p['part_period_s']:.1f} s, off by {100 * p['mismatch']:.1f} %)"
                )
            else:
                lines.append(
                    f'   periodic error {s["pe_amplitude_arcsec"]:.2f}" at {s["pe_period_s"]:.1f} s: no known part '
                    f"within {100 * p['tolerance']:.0f} % (the nearest, {p['nearest']} x{p['harmonic']} at "
                    f"{p['part_period_s']:.1f} s, is {100 * p['mismatch']:.0f} % off: add the part with --parts)"
                )
        for f in s.get("plots", []):
            lines.append(f"   plot {f}")
    return "\n".join(lines)
