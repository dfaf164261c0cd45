"""Pointing model: least-squares fit of named terms to pointing points, applied to every goto.

A *point* pairs the observed (refracted) place of a star, from a Sync or a
plate solve, with the axis angles the mount read at that moment.  The fit
minimises the on-sky residuals (axis-1 rows weighted by cos of axis 2), gives
each coefficient its standard error from the covariance, then selects terms:
redundant ones (rank), ones the points cannot separate from another term
(|correlation| > max_corr) and ones the data do not support (|c| < t_min * sigma)
are dropped one at a time, least significant first, after points further than
``clip`` times a robust (median-based) scatter from the model have been rejected (a misidentified star must
not poison the model).  The zero points (IH/ID, IA/IE) are always kept.

``demand`` turns ideal axis angles into the angles to drive to;
``ideal_from_axis`` inverts it for position reports.  Coefficients are kept
in arcseconds; the model saves to and loads from JSON.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, field

import erfa
import numpy as np

from host.pointing import geometry as G
from host.pointing.terms import ALTAZ, ALWAYS, EQ, TERM_SETS, Ctx, lookup

AS2R = G.AS2R
FORMAT = "skyaxis-pointing-model/1"


@dataclass
class Point:
    """One measurement: where a star really was (observed place) and where the axes were."""
    ha: float                        # observed hour angle of the star, rad
    dec: float                       # observed declination, rad
    axis1: float                     # axis angles read at that instant, rad
    axis2: float
    when: str = ""                   # ISO UTC, for the record
    label: str = ""


@dataclass
class Fit:
    terms: list[str]
    coef_arcsec: dict
    sigma_arcsec: dict
    rms_arcsec: float
    n_points: int
    n_used: int
    rejected: list[int] = field(default_factory=list)
    dropped: list[str] = field(default_factory=list)
    residuals_arcsec: list = field(default_factory=list)     # per point (on-sky axis 1, axis 2)


class PointingModel:
    def __init__(self, mount: str = EQ, lat_deg: float = 44.7277, terms: list[str] | None = None):
        if mount not in (EQ, ALTAZ):
            raise ValueError(f"mount type {mount!r}: expected {EQ!r} or {ALTAZ!r}")
        self.mount = mount
        self.lat = math.radians(lat_deg)
        self.requested = list(terms or TERM_SETS[mount])
        lookup(self.requested)
        self.coef_arcsec: dict[str, float] = {}
        self.fit_result: Fit | None = None

    # ---- geometry ----

    def ideal_axes(self, ha: float, dec: float, side: int = G.PIER_EAST) -> tuple[float, float]:
        if self.mount == EQ:
            return G.axes_for(ha, dec, side)
        az, alt = erfa.hd2ae(ha, dec, self.lat)
        return float(az), float(alt)

    def sky_of_ideal(self, a1: float, a2: float) -> tuple[float, float]:
        if self.mount == EQ:
            ha, dec, _ = G.sky_from_axes(a1, a2)
            return ha, dec
        ha, dec = erfa.ae2hd(a1, a2, self.lat)
        return float(ha), float(dec)

    def _ctx(self, a1: float, a2: float) -> Ctx:
        if self.mount == EQ:
            ha, dec = self.sky_of_ideal(a1, a2)
            az, alt = erfa.hd2ae(ha, dec, self.lat)
        else:
            az, alt = a1, a2
            ha, dec = erfa.ae2hd(az, alt, self.lat)
        pa = erfa.hd2pa(ha, dec, self.lat)
        return Ctx(self.lat, float(ha), float(dec), float(az), float(alt), float(pa))

    def _basis(self, term, a1: float, a2: float, ctx: Ctx) -> tuple[float, float]:
        """A term's axis correction per radian of coefficient, in this mount's axis frame."""
        if term.frame == self.mount:
            return term.f(a1, a2, ctx)
        eps = 1e-6
        if self.mount == EQ:          # an alt-az term on an equatorial mount
            d_az, d_alt = term.f(ctx.az, ctx.alt, ctx)
            h1, d1 = erfa.ae2hd(ctx.az + eps * d_az, ctx.alt + eps * d_alt, self.lat)
            dh, dd = G.wrap_pi(h1 - ctx.ha) / eps, (d1 - ctx.dec) / eps
            return (dh, -dd) if G.side_of(a2) == G.PIER_WEST else (dh, dd)
        d_h, d_d = term.f(ctx.ha, ctx.dec, ctx)    # an equatorial term on an alt-az mount
        az1, alt1 = erfa.hd2ae(ctx.ha + eps * d_h, ctx.dec + eps * d_d, self.lat)
        return G.wrap_pi(az1 - ctx.az) / eps, (alt1 - ctx.alt) / eps

    def correction(self, a1: float, a2: float) -> tuple[float, float]:
        """Sum of the fitted terms at these axis angles, radians."""
        if not self.coef_arcsec:
            return 0.0, 0.0
        ctx = self._ctx(a1, a2)
        c1 = c2 = 0.0
        for term in lookup(self.coef_arcsec):
            k = self.coef_arcsec[term.name] * AS2R
            f1, f2 = self._basis(term, a1, a2, ctx)
            c1 += k * f1
            c2 += k * f2
        return c1, c2

    def demand(self, a1: float, a2: float) -> tuple[float, float]:
        """Ideal axis angles -> the axis angles to drive to (terms evaluated at the result)."""
        d1, d2 = a1, a2
        for _ in range(3):
            c1, c2 = self.correction(d1, d2)
            d1, d2 = a1 + c1, a2 + c2
        return d1, d2

    def ideal_from_axis(self, a1: float, a2: float) -> tuple[float, float]:
        c1, c2 = self.correction(a1, a2)
        return a1 - c1, a2 - c2

    def residual_arcsec(self, p: Point) -> tuple[float, float]:
        """(on-sky axis-1, axis-2) residual of a point against this model, arcsec."""
        i1, i2 = self.ideal_axes(p.ha, p.dec, G.side_of(p.axis2) if self.mount == EQ else 0)
        if self.mount == ALTAZ:
            i1 = G.near_azimuth(i1, p.axis1)
        m1, m2 = self.ideal_from_axis(p.axis1, p.axis2)
        return (G.wrap_pi(m1 - i1) * abs(math.cos(p.axis2)) / AS2R, G.wrap_pi(m2 - i2) / AS2R)

    # ---- fit ----

    def _rows(self, points: list[Point], names: list[str]):
        terms = lookup(names)
        rows, y = [], []
        for p in points:
            side = G.side_of(p.axis2) if self.mount == EQ else 0
            i1, i2 = self.ideal_axes(p.ha, p.dec, side)
            if self.mount == ALTAZ:
                i1 = G.near_azimuth(i1, p.axis1)
            w = abs(math.cos(p.axis2))
            ctx = self._ctx(p.axis1, p.axis2)
            b = [self._basis(t, p.axis1, p.axis2, ctx) for t in terms]
            rows.append([f1 * w for f1, _ in b])
            y.append(G.wrap_pi(p.axis1 - i1) * w)
            rows.append([f2 for _, f2 in b])
            y.append(G.wrap_pi(p.axis2 - i2))
        return np.array(rows, dtype=float).reshape(len(y), len(terms)), np.array(y) / AS2R

    @staticmethod
    def _solve(a: np.ndarray, y: np.ndarray):
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        r = y - a @ coef
        dof = len(y) - a.shape[1]
        s2 = float(r @ r) / dof if dof > 0 else float("nan")
        try:
            inv = np.linalg.inv(a.T @ a)
            d = np.sqrt(np.abs(np.diag(inv)))
            corr = inv / np.outer(d, d)
            sig = d * math.sqrt(s2) if s2 == s2 else np.full(a.shape[1], np.nan)
        except np.linalg.LinAlgError:
            sig = np.full(a.shape[1], np.inf)
            corr = np.eye(a.shape[1])
        return coef, sig, r, corr

    def fit(self, points: list[Point], select: bool = True, t_min: float = 2.0, clip: float = 4.0,
            max_corr: float = 0.98) -> Fit:
        if not points:
            raise ValueError("no pointing points to fit")
        names = list(self.requested)
        dropped: list[str] = []
        used = list(range(len(points)))
        rejected: list[int] = []
        while True:
            pts = [points[i] for i in used]
            # never more unknowns than equations (keep two degrees of freedom when possible)
            while len(names) > max(2, 2 * len(pts) - 2) and any(n not in ALWAYS for n in names):
                n = [n for n in names if n not in ALWAYS][-1]
                names.remove(n)
                dropped.append(f"{n} (too few points)")
            a, y = self._rows(pts, names)
            raw = np.hypot(y[0::2], y[1::2])
            if float(np.median(raw)) > 2 * 3600:
                raise ValueError(f"the axis angles are {float(np.median(raw)) / 3600:.1f} deg (median) from the "
                                 f"ideal {self.mount} axes of their stars: wrong mount type or axis convention?")
            # redundant terms: removing them leaves the rank unchanged
            rank = np.linalg.matrix_rank(a, tol=1e-9 * max(1.0, np.abs(a).max()))
            while rank < len(names):
                for n in reversed([n for n in names if n not in ALWAYS]):
                    k = names.index(n)
                    if np.linalg.matrix_rank(np.delete(a, k, axis=1), tol=1e-9 * max(1.0, np.abs(a).max())) == rank:
                        names.remove(n)
                        dropped.append(f"{n} (degenerate with the others on these points)")
                        a = np.delete(a, k, axis=1)
                        break
                else:
                    break
            coef, sig, r, corr = self._solve(a, y)
            per_point = np.hypot(r[0::2], r[1::2])
            rms = float(math.sqrt(np.mean(per_point ** 2)))
            # outliers first (a wrong star would make real terms look insignificant), judged
            # against a robust scale: the per-point RMS implied by the median residual
            robust = float(np.median(per_point)) * 1.2
            if len(used) >= 6 and len(rejected) < len(points) // 5 and len(y) > len(names) + 2:
                worst = int(np.argmax(per_point))
                if per_point[worst] > max(clip * robust, 1.0):
                    rejected.append(used.pop(worst))
                    continue
            if select and len(y) > len(names):
                t = [abs(c) / s if s > 0 else math.inf for c, s in zip(coef, sig)]
                # terms the points cannot tell apart (|correlation| > max_corr, e.g. IH, CH and NP
                # from stars on one pier side over a small Dec range): keep the more significant
                pair = None
                for i in range(len(names)):
                    for j in range(i + 1, len(names)):
                        if abs(corr[i, j]) > max_corr and (names[i] not in ALWAYS or names[j] not in ALWAYS):
                            cands = [k for k in (i, j) if names[k] not in ALWAYS]
                            k = min(cands, key=lambda k: t[k])
                            if pair is None or t[k] < pair[0]:
                                pair = (t[k], names[k], names[j if k == i else i], corr[i, j])
                if pair is not None:
                    names.remove(pair[1])
                    dropped.append(f"{pair[1]} (not separable from {pair[2]} on these points: "
                                   f"correlation {pair[3]:+.3f})")
                    continue
                cand = [(t[k], n) for k, n in enumerate(names) if n not in ALWAYS and t[k] < t_min]
                if cand:
                    _, n = min(cand)
                    names.remove(n)
                    dropped.append(f"{n} (not significant: |c| < {t_min:g} sigma)")
                    continue
            break
        self.coef_arcsec = {n: float(c) for n, c in zip(names, coef)}
        res = [self.residual_arcsec(p) for p in points]
        self.fit_result = Fit(names, dict(self.coef_arcsec), {n: float(s) for n, s in zip(names, sig)},
                              rms, len(points), len(used), sorted(rejected), dropped,
                              [(round(r1, 4), round(r2, 4)) for r1, r2 in res])
        return self.fit_result

    def clear(self) -> None:
        self.coef_arcsec = {}
        self.fit_result = None

    # ---- persistence ----

    def to_dict(self) -> dict:
        return {"format": FORMAT, "mount": self.mount, "latitude_deg": math.degrees(self.lat),
                "requested_terms": self.requested, "coef_arcsec": self.coef_arcsec,
                "fit": asdict(self.fit_result) if self.fit_result else None}

    @classmethod
    def from_dict(cls, d: dict) -> PointingModel:
        if d.get("format") != FORMAT:
            raise ValueError(f"not a skyaxis pointing model (format {d.get('format')!r}, expected {FORMAT!r})")
        m = cls(d["mount"], float(d["latitude_deg"]), d.get("requested_terms"))
        lookup(d["coef_arcsec"])
        m.coef_arcsec = {k: float(v) for k, v in d["coef_arcsec"].items()}
        if d.get("fit"):
            m.fit_result = Fit(**d["fit"])
        return m

    def save(self, path: str) -> None:
        tmp = path + ".new"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(self.to_dict(), f, indent=1)
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: str) -> PointingModel:
        with open(path, encoding="utf-8") as f:
            try:
                d = json.load(f)
            except ValueError as e:
                raise ValueError(f"{path}: not JSON ({e})") from None
        return cls.from_dict(d)
