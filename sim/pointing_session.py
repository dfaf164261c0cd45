"""A pointing session on the simulated sky, without the board: Sync, model points, gotos, errors.

The bridge's sky <-> axis mapping (ERFA observed place in the *assumed* air,
ideal German-equatorial or alt-az geometry, optional pointing model) meets the
true sky of ``sim.sky.Sky`` (rigorous geometry with the mount's errors, the
*true* air).  Host axis angles = true axis angles + the Sync zero, as on the
board.  Used by the pointing-model tests and by ``python -m host.tools
pointing-model --simulate`` to make a points file; the same scenario runs
through the real board and link in tests/host/test_pointing_e2e.py.
"""

from __future__ import annotations

import datetime as dt
import math
import random

import erfa

from host.astro.astrometry import Astrometry, Site
from host.pointing import geometry as G
from host.pointing.model import Point, PointingModel
from sim.sky import AS2R, MountErrors, PlateSolver, Sky, centred_axes


def separation_arcsec(ra1, dec1, ra2, dec2) -> float:
    return float(erfa.seps(ra1, dec1, ra2, dec2)) / AS2R


class Session:
    def __init__(self, errors: MountErrors | None = None, site: Site | None = None,
                 mount: str = "equatorial", when: dt.datetime | None = None,
                 solver_noise_arcsec: float = 0.2, seed: int = 3):
        self.site = site or Site()
        self.astro = Astrometry(self.site)
        self.sky = Sky(self.site, errors or MountErrors(), mount)
        self.mount = mount
        self.lat = math.radians(self.site.latitude_deg)
        self.when = when or dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)
        self.solver = PlateSolver(self.sky, solver_noise_arcsec, seed)
        self.rng = random.Random(seed)
        self.zero = (0.0, 0.0)          # host axis angle - true axis angle (the Sync constants)
        self.model: PointingModel | None = None

    # ---- sky ----

    def star_at(self, az: float, alt: float) -> tuple[float, float]:
        ha, dec = erfa.ae2hd(az, alt, self.lat)
        return self.astro.observed_hd_to_apparent(float(ha), float(dec), self.when)

    def random_stars(self, n: int, min_alt_deg: float = 20.0) -> list[tuple[float, float]]:
        """Stars spread evenly over the sky above min_alt (uniform in solid angle)."""
        s0 = math.sin(math.radians(min_alt_deg))
        return [self.star_at(self.rng.uniform(0, 2 * math.pi), math.asin(self.rng.uniform(s0, 1.0)))
                for _ in range(n)]

    def grid_stars(self, n: int, min_alt_deg: float = 20.0) -> list[tuple[float, float]]:
        """n stars on a spiral covering the sky above min_alt evenly (how one plans model points)."""
        s0 = math.sin(math.radians(min_alt_deg))
        golden = math.pi * (3 - math.sqrt(5))
        return [self.star_at((k * golden) % (2 * math.pi), math.asin(s0 + (1 - s0) * (k + 0.5) / n))
                for k in range(n)]

    # ---- the bridge's side ----

    def side_for(self, ha: float) -> int:
        return G.PIER_WEST if G.wrap_pi(ha) < 0 else G.PIER_EAST

    def host_axes(self, ra: float, dec: float, side: int | None = None, reference_az: float = 0.0):
        """What the bridge would command for this apparent place (model applied if any)."""
        _, _, ha, d = self.astro.apparent_to_observed(ra, dec, self.when)
        if self.mount == "equatorial":
            s = self.side_for(ha) if side is None else side
            a = G.axes_for(ha, d, s)
        else:
            az, alt = erfa.hd2ae(ha, d, self.lat)
            a = (G.near_azimuth(float(az), reference_az), float(alt))
        return self.model.demand(*a) if self.model else a

    def true_of_host(self, a):
        return a[0] - self.zero[0], a[1] - self.zero[1]

    def goto_error_arcsec(self, ra: float, dec: float, side: int | None = None) -> float:
        tr, td = self.sky.tube_apparent(*self.true_of_host(self.host_axes(ra, dec, side)), self.when)
        return separation_arcsec(ra, dec, tr, td)

    def centre(self, ra: float, dec: float, side: int | None = None):
        """Goto, then re-centre on plate solves: the host axis angles with the star centred."""
        a = self.host_axes(ra, dec, side)
        side_fn = G.side_of if self.mount == "equatorial" else (lambda a2: 0)
        t = centred_axes(self.sky, ra, dec, self.when, self.true_of_host(a), side_fn, G.axes_for)
        return t[0] + self.zero[0], t[1] + self.zero[1]

    def sync(self, ra: float, dec: float, side: int | None = None) -> None:
        """Seed 000 P0-3 on a centred star: the zero constants that make the host see it there
        (side: the pier side to take it on; default the side the hour angle picks)."""
        a = self.host_axes(ra, dec, side)
        t = self.true_of_host(self.centre(ra, dec, side))
        self.zero = (a[0] - t[0], a[1] - t[1])

    def point(self, ra: float, dec: float, side: int | None = None) -> Point:
        """A model point as a Sync makes one: centre the star (solve, re-centre), then pair the
        solved place (plate-solver noise included) with the host's axis angles."""
        a = self.centre(ra, dec, side)
        sr, sd = self.solver.solve(*self.true_of_host(a), self.when)
        _, _, ha, d = self.astro.apparent_to_observed(sr, sd, self.when)
        return Point(ha, d, a[0], a[1], self.when.isoformat())

    def build_model(self, n: int, terms=None, **fit_kw) -> PointingModel:
        pts = [self.point(ra, dec) for ra, dec in self.grid_stars(n)]
        m = PointingModel(self.mount, self.site.latitude_deg, terms)
        m.fit(pts, **fit_kw)
        self.model = m
        return m

    # ---- evaluations (seed 000 §5.3) ----

    def absolute_rms(self, stars) -> float:
        e = [self.goto_error_arcsec(r, d) for r, d in stars]
        return math.sqrt(sum(x * x for x in e) / len(e))

    def flip_errors(self, stars) -> list[float]:
        """The same star from both pier sides: the distance between the two true pointings."""
        out = []
        for ra, dec in stars:
            p = [self.sky.tube_apparent(*self.true_of_host(self.host_axes(ra, dec, side)), self.when)
                 for side in (G.PIER_EAST, G.PIER_WEST)]
            out.append(separation_arcsec(p[0][0], p[0][1], p[1][0], p[1][1]))
        return out

    def relative_errors(self, stars, offset_arcsec: float = 60.0) -> list[float]:
        """Offsets of 1' in RA and in Dec from each star: |true offset - commanded offset| (vectors)."""
        out = []
        for ra, dec in stars:
            side = self.side_for(self.astro.apparent_to_observed(ra, dec, self.when)[2])
            p0 = self.sky.tube_apparent(*self.true_of_host(self.host_axes(ra, dec, side)), self.when)
            for dra, ddec in ((offset_arcsec * AS2R / math.cos(dec), 0.0), (0.0, offset_arcsec * AS2R)):
                p1 = self.sky.tube_apparent(*self.true_of_host(self.host_axes(ra + dra, dec + ddec, side)),
                                            self.when)
                out.append(separation_arcsec(p0[0] + dra, p0[1] + ddec, p1[0], p1[1]))
        return out
