"""Learn a periodic-error correction from guide corrections, and say which part causes it.

Input: samples of the correction the guider needed, y (pulses, + = toward +X), at
times t (s) and motor coordinates M (pulses, the board's PEC phase reference).  y is
the sum of every guide pulse sent so far minus the star offset still measured (when
the guider reports it; PHD2 logs do), so y(t) = -PE(M) * K + drift.

Model (least squares, numpy):
    y = c0 + c1 t + c2 t^2 + sum_k a_k cos(2 pi M / P_k) + b_k sin(2 pi M / P_k)
with one term per harmonic of every declared part (periods exact, parts.py) that
the record covers at least ``min_cycles`` times and the sampling resolves, and
terms at periods the record shows but no part explains, found one at a time in
the residual's periodogram (as a function of M, so the frequency is per pulse)
and refined to the peak.  The fit is repeated with samples beyond 5 robust sigma
(MAD) rejected -- a star lost for a frame, a cosmic ray, a bump.  Terms whose
amplitude is below ``snr`` times its standard error are dropped: the data do not
support them.  An unexplained period is compared with every part's harmonics and
assigned when it matches within the record's frequency resolution (seed 000
§5.1's diagnosis, automated); otherwise it is reported as an unknown part, with
its ratio to the nearest known part.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from host.pec.parts import Part


@dataclass
class Component:
    part: str                      # a declared part, or "unknown"
    harmonic: int
    period_pulses: Fraction        # exact for declared parts, a close fraction for found ones
    a_pulses: float                # y term: a cos(2 pi M / P) + b sin(2 pi M / P)
    b_pulses: float
    sigma_pulses: float = 0.0      # standard error of the amplitude

    @property
    def amplitude_pulses(self) -> float:
        return math.hypot(self.a_pulses, self.b_pulses)

    def key(self) -> tuple:
        return (self.part, self.harmonic, self.period_pulses)


@dataclass
class Learned:
    components: list
    drift_pulses_s: float
    rms_in_pulses: float           # y about the drift: the periodic error the guider fought
    rms_out_pulses: float          # residual after the model
    samples: int
    rejected: int
    span_pulses: float
    span_s: float
    warnings: list = field(default_factory=list)


def _design(t, m, periods):
    cols = [np.ones_like(t), t, t * t]
    for p in periods:
        w = 2 * math.pi * m / p
        cols += [np.cos(w), np.sin(w)]
    return np.column_stack(cols)


def _fit(t, m, y, periods, keep):
    A = _design(t, m, periods)
    # scale the drift columns so the normal matrix is well conditioned
    scale = np.ones(A.shape[1])
    ts = max(1.0, float(np.max(np.abs(t))))
    scale[1], scale[2] = ts, ts * ts
    As = A / scale
    c, *_ = np.linalg.lstsq(As[keep], y[keep], rcond=None)
    r = y - As @ c
    dof = max(1, int(keep.sum()) - A.shape[1])
    s2 = float(np.sum(r[keep] ** 2) / dof)
    try:
        cov = np.linalg.inv(As[keep].T @ As[keep]) * s2
    except np.linalg.LinAlgError:
        cov = np.full((A.shape[1], A.shape[1]), np.inf)
    return c / scale, np.sqrt(np.abs(np.diag(cov))) / scale, r


def _robust_fit(t, m, y, periods, keep0):
    keep = keep0.copy()
    for _ in range(4):
        c, se, r = _fit(t, m, y, periods, keep)
        med = float(np.median(r[keep]))
        mad = 1.4826 * float(np.median(np.abs(r[keep] - med))) or 1e-12
        new = keep0 & (np.abs(r - med) <= 5 * mad)
        if (new == keep).all():
            break
        keep = new
    return c, se, r, keep


def _periodogram(m, r, freqs):
    """Amplitude of the best sinusoid in M at each frequency (cycles per pulse)."""
    out = np.empty(len(freqs))
    for i, f in enumerate(freqs):
        w = 2 * math.pi * f * m
        A = np.column_stack([np.cos(w), np.sin(w), np.ones_like(m)])
        c, *_ = np.linalg.lstsq(A, r, rcond=None)
        out[i] = math.hypot(c[0], c[1])
    return out


def _refine(m, r, f0, df):
    """Peak of the periodogram near f0, to a small fraction of the resolution."""
    lo, hi = f0 - df, f0 + df
    for _ in range(3):
        fs = np.linspace(lo, hi, 21)
        amps = _periodogram(m, r, fs)
        k = int(np.argmax(amps))
        step = fs[1] - fs[0]
        lo, hi = fs[k] - step, fs[k] + step
    return float(fs[k])


def _nearest_part(period, parts, ppr, span):
    """The part harmonic nearest in frequency; matched if within the record's resolution."""
    best = None
    for p in parts:
        for h in range(1, 9):
            ph = float(p.period_pulses(ppr, h))
            df = abs(1 / period - 1 / ph)
            if best is None or df < best[0]:
                best = (df, p, h, ph)
    df, p, h, ph = best
    return (p, h) if df * span < 0.5 else None, (p, h, ph)


def learn(t_s: Sequence[float], motor: Sequence[float], y_pulses: Sequence[float], parts: list[Part],
          ppr: Fraction, *, harmonics: int = 3, max_unknown: int = 3, min_cycles: float = 2.0,
          snr: float = 4.0, min_amplitude_pulses: float = 0.05) -> Learned:
    t = np.asarray(t_s, dtype=float)
    m = np.asarray(motor, dtype=float)
    y = np.asarray(y_pulses, dtype=float)
    if not (len(t) == len(m) == len(y)):
        raise ValueError("t, motor and y must have the same length")
    if len(t) < 30:
        raise ValueError(f"{len(t)} samples: at least 30 are needed to learn a periodic error")
    if not (np.isfinite(t).all() and np.isfinite(m).all() and np.isfinite(y).all()):
        raise ValueError("samples contain NaN or infinite values")
    order = np.argsort(t)
    t, m, y = t[order] - t[order][0], m[order], y[order]
    span = float(m.max() - m.min())
    if span <= 0:
        raise ValueError("the motor coordinate did not move: the axis was not tracking")
    dm = float(np.median(np.abs(np.diff(m)))) or 1.0
    warnings = []
    comps: list[Component] = []
    for p in parts:
        for h in range(1, harmonics + 1):
            per = p.period_pulses(ppr, h)
            if span >= min_cycles * float(per) and float(per) >= 4 * dm:
                comps.append(Component(p.name, h, per, 0.0, 0.0))
    longest = max((float(c.period_pulses) for c in comps), default=0.0)
    keep0 = np.ones(len(t), dtype=bool)

    def fit(cs):
        c, se, r, keep = _robust_fit(t, m, y, [float(x.period_pulses) for x in cs], keep0)
        for i, x in enumerate(cs):
            x.a_pulses, x.b_pulses = float(c[3 + 2 * i]), float(c[4 + 2 * i])
            x.sigma_pulses = float(math.hypot(se[3 + 2 * i], se[4 + 2 * i]) / math.sqrt(2))
        return c, r, keep

    c, r, keep = fit(comps)
    # periods the declared parts do not explain
    f_lo, f_hi = min_cycles / span, 1 / (4 * dm)
    if f_hi > f_lo:
        freqs = np.arange(f_lo, f_hi, 0.25 / span)
        for _ in range(max_unknown):
            amps = _periodogram(m[keep], r[keep], freqs)
            k = int(np.argmax(amps))
            noise = float(np.std(r[keep])) * math.sqrt(2 / keep.sum())
            if amps[k] < max(snr * noise * 1.5, min_amplitude_pulses):
                break
            f = _refine(m[keep], r[keep], float(freqs[k]), 0.5 / span)
            per = Fraction(1 / f).limit_denominator(max(1, int((1 << 29) // (1 / f + 1))))
            match, _ = _nearest_part(float(per), parts, ppr, span)
            if match is not None and any(x.part == match[0].name and x.harmonic == match[1] for x in comps):
                break                       # already modelled: what is left is its leakage
            if match is not None:
                comps.append(Component(match[0].name, match[1], match[0].period_pulses(ppr, match[1]), 0, 0))
            else:
                comps.append(Component("unknown", 1, per, 0.0, 0.0))
            c, r, keep = fit(comps)
        # refine the found periods once more with everything else fitted
        for x in comps:
            if x.part == "unknown":
                others = [o for o in comps if o is not x]
                _, r_o, keep_o = fit(others)
                f = _refine(m[keep_o], r_o[keep_o], 1 / float(x.period_pulses), 0.25 / span)
                x.period_pulses = Fraction(1 / f).limit_denominator(max(1, int((1 << 29) // (1 / f + 1))))
                c, r, keep = fit(comps)
    # drop what the data do not support
    while True:
        weak = [x for x in comps if x.amplitude_pulses < max(snr * x.sigma_pulses, min_amplitude_pulses)]
        if not weak:
            break
        comps.remove(min(weak, key=lambda x: x.amplitude_pulses / max(x.sigma_pulses, 1e-12)))
        c, r, keep = fit(comps)
    cycles = span / longest if longest else 0.0
    if comps and cycles < 4.95:
        warnings.append(f"the record covers {cycles:.1f} cycles of the longest part period; "
                        "5 or more average the guiding noise down")
    base = y - (c[0] + c[1] * t + c[2] * t * t)
    return Learned(comps, float(c[1]), float(np.std(base[keep])), float(np.std(r[keep])),
                   len(t), int((~keep).sum()), span, float(t[-1]), warnings)


def describe(x: Component, parts: list[Part], ppr: Fraction, track_hz: float | None,
             arcsec_per_pulse: float, span: float) -> dict:
    """A component as a report row: part, period in pulses and seconds, amplitude in arcsec."""
    per = float(x.period_pulses)
    row = {"part": x.part, "harmonic": x.harmonic, "period_pulses": per,
           "period_s": per / track_hz if track_hz else None,
           "amplitude_arcsec": x.amplitude_pulses * arcsec_per_pulse,
           "sigma_arcsec": x.sigma_pulses * arcsec_per_pulse,
           "phase_deg": math.degrees(math.atan2(x.b_pulses, x.a_pulses))}
    if x.part == "unknown":
        _, (p, h, ph) = _nearest_part(per, parts, ppr, span)
        row["nearest"] = {"part": p.name, "harmonic": h, "period_pulses": ph, "ratio": ph / per}
    return row
