"""Seed 000 §5.3-5.4's pointing runs as the paper ran them, on the simulated sky.

    python -m sim.paper_pointing [--iterations 3] [--seed 3] [--json]

The project's own evaluations (sim/pointing_session.py: goto errors over a sky grid,
1' offsets in RA *and* Dec, both pier sides on the truth) stay as they are; these are the
paper's protocols beside them, named by the paper's procedure numbers (SEEDS.md):

P0-6 absolute  Sync on a star at the zenith (plate solve and Sync), then lower the tube in RA
               in one-hour steps at the zenith's declination, 0 -> 20 h (t = 0, 23, 22, 21,
               20 h) and back 20 -> 0 h, the commanded places the same both ways; at each
               step the difference between the mount's idea of where it points and the plate
               solve; the mean of `iterations` runs (the paper: 3).  Table 2's layout.
P0-7 relative  at each of t = 0, 23, 22, 21, 20 h: Sync there, move 1 minute in RA with Dec
               clamped, solve, compare with the commanded 1-minute move.  "One minute" in RA
               is read as one minute of *time* (15' of arc on the equator): the paper counts RA
               and t in time units throughout (the choice is written down in docs/pointing.md).
               Table 3's layout.
P0-8 flip      Sync on the zenith star on one side of the pier, point at the same star from the
               other side, solve: the flip error (the paper: 2'30" RMS, from backlash in the
               worm and the bearings - mechanics this sky model does not have; here it is the
               geometry's share: collimation and non-perpendicularity, which change sign
               across the pier).
P0-9 §5.4      after a goto, solve, then either move by the measured error or re-Sync on the
               solved place and go to the target again; the residual of each.

Plate solves are the simulated solver's (sim.sky.PlateSolver: the true pointing plus 0.2"
noise), not astrometry.net on rendered frames (that path is tests/host/test_platesolve.py's).
The errors come from the default mount errors (sim.sky.MountErrors: polar misalignment,
collimation, non-perpendicularity, tube flexure, air the bridge misjudges).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys

from host.pointing import geometry as G
from sim.pointing_session import Session, separation_arcsec
from sim.sky import AS2R

PAPER_T_H = (0, 23, 22, 21, 20, 21, 22, 23, 0)          # Table 2's positions (forward, then back)
PAPER_TABLE2_ARCSEC = (7, 14, 16, 18, 15, 18, 19, 17, 14)
PAPER_TABLE3_T_H = (0, 23, 22, 21, 20)
PAPER_TABLE3_ARCSEC = (0.1, 0.2, 0.1, 0.0, 0.1)
PAPER_FLIP_RMS_ARCSEC = 150.0
RA_MINUTE_RAD = math.radians(15.0 / 60.0)                 # one minute of time in RA


def _ha_rad(t_h: float) -> float:
    """The paper's t (0..24 h, 23 h = one hour east of the meridian) as a signed hour angle."""
    return math.radians(15.0 * (t_h - 24.0 if t_h > 12 else t_h))


class PaperRuns:
    def __init__(self, seed: int = 3, session: Session | None = None):
        self.s = session or Session(seed=seed)
        self.lat = self.s.lat

    def place(self, t_h: float, dec: float | None = None) -> tuple[float, float]:
        """The apparent place at hour angle t and the zenith's declination (observed place)."""
        return self.s.astro.observed_hd_to_apparent(_ha_rad(t_h), self.lat if dec is None else dec, self.s.when)

    def _pointing_error(self, ra: float, dec: float, side: int) -> tuple[float, float]:
        """Goto (ra, dec) on the given pier side, solve: (separation, RA difference on the sky), arcsec."""
        s = self.s
        a = s.host_axes(ra, dec, side)
        sr, sd = s.solver.solve(*s.true_of_host(a), s.when)
        d_ra = (math.remainder(ra - sr, 2 * math.pi)) * math.cos(dec) / AS2R
        return separation_arcsec(ra, dec, sr, sd), d_ra

    def absolute(self, iterations: int = 3) -> list[float]:
        """P0-6: the mean absolute error at each of Table 2's positions."""
        # the tube is lowered toward the eastern horizon on one side of the pier: the Sync at
        # the zenith is taken on that side too (a flip between them would add the flip error)
        side = self.s.side_for(_ha_rad(23))
        runs = []
        for _ in range(iterations):
            self.s.sync(*self.place(0), side)
            runs.append([self._pointing_error(*self.place(t), side)[0] for t in PAPER_T_H])
        return [statistics.fmean(col) for col in zip(*runs)]

    def relative(self, iterations: int = 3) -> list[float]:
        """P0-7: |solved move - commanded 1-minute RA move| at each of Table 3's positions."""
        s = self.s
        out = []
        for t in PAPER_TABLE3_T_H:
            errs = []
            for _ in range(iterations):
                ra, dec = self.place(t)
                s.sync(ra, dec)
                side = s.side_for(_ha_rad(t))
                a0 = s.host_axes(ra, dec, side)
                p0 = s.solver.solve(*s.true_of_host(a0), s.when)
                # lower the tube toward the horizon: RA grows as the hour angle falls (east)
                ra1 = ra + RA_MINUTE_RAD
                a1 = (s.host_axes(ra1, dec, side)[0], a0[1])                  # Dec clamped
                p1 = s.solver.solve(*s.true_of_host(a1), s.when)
                moved = math.remainder(p1[0] - p0[0], 2 * math.pi)
                errs.append(abs(moved - (ra1 - ra)) * math.cos(dec) / AS2R)
            out.append(statistics.fmean(errs))
        return out

    def flip(self, iterations: int = 3) -> list[float]:
        """P0-8: Sync on the zenith star on the west side, point at it from the east side, solve."""
        s = self.s
        out = []
        for _ in range(iterations):
            ra, dec = self.place(0)
            side = s.side_for(_ha_rad(0))
            s.sync(ra, dec, side)
            other = G.PIER_EAST if side == G.PIER_WEST else G.PIER_WEST
            a = s.host_axes(ra, dec, other)
            sr, sd = s.solver.solve(*s.true_of_host(a), s.when)
            out.append(separation_arcsec(ra, dec, sr, sd))
        return out

    def correction(self, t_h: float = 21.0) -> dict:
        """P0-9 (§5.4) after a goto at t: the error, then the residual of each correction."""
        s = self.s
        side = s.side_for(_ha_rad(t_h))
        s.sync(*self.place(0), side)
        ra, dec = self.place(t_h, self.lat - math.radians(20))
        a = s.host_axes(ra, dec, side)
        sr, sd = s.solver.solve(*s.true_of_host(a), s.when)
        before = separation_arcsec(ra, dec, sr, sd)
        # (a) move by the measured error: the observed-place difference applied to the axes
        _, _, ha_t, d_t = s.astro.apparent_to_observed(ra, dec, s.when)
        _, _, ha_s, d_s = s.astro.apparent_to_observed(sr, sd, s.when)
        ideal_t = G.axes_for(ha_t, d_t, side)
        ideal_s = G.axes_for(ha_s, d_s, side)
        moved = (a[0] + (ideal_t[0] - ideal_s[0]), a[1] + (ideal_t[1] - ideal_s[1]))
        tr, td = s.sky.tube_apparent(*s.true_of_host(moved), s.when)
        after_move = separation_arcsec(ra, dec, tr, td)
        # (b) Sync on the solved place, then go to the target again
        zero = s.zero
        a_s = s.host_axes(sr, sd, side)
        s.zero = (zero[0] + (a_s[0] - a[0]), zero[1] + (a_s[1] - a[1]))
        tr, td = s.sky.tube_apparent(*s.true_of_host(s.host_axes(ra, dec, side)), s.when)
        after_resync = separation_arcsec(ra, dec, tr, td)
        return {"t_h": t_h, "before_arcsec": before, "after_move_arcsec": after_move,
                "after_resync_arcsec": after_resync}

    def project_variants(self) -> dict:
        """The project's own evaluations on the same sky, after the same zenith Sync."""
        s = self.s
        s.sync(*self.place(0), s.side_for(_ha_rad(23)))
        stars = s.grid_stars(24)
        return {"absolute_rms_arcsec": s.absolute_rms(stars),
                "relative_rms_arcsec": math.sqrt(statistics.fmean(e * e for e in s.relative_errors(stars[:8]))),
                "flip_rms_arcsec": math.sqrt(statistics.fmean(e * e for e in s.flip_errors(stars[:8])))}


def rms(v) -> float:
    return math.sqrt(statistics.fmean(x * x for x in v))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim.paper_pointing", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iterations", type=int, default=3, help="runs averaged per position (paper: 3)")
    ap.add_argument("--seed", type=int, default=3, help="plate-solver noise seed")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    a = ap.parse_args(argv)
    if a.iterations < 1:
        ap.error("--iterations must be at least 1")
    r = PaperRuns(seed=a.seed)
    res = {"absolute": r.absolute(a.iterations), "relative": r.relative(a.iterations),
           "flip": r.flip(a.iterations), "correction": r.correction(), "project": r.project_variants()}
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    print("P0-6 absolute pointing error (Sync at the zenith, 1 h steps in RA out and back), arcsec")
    print("  t (h)      " + " ".join(f"{t:>5}" for t in PAPER_T_H))
    print("  paper      " + " ".join(f"{v:>5}" for v in PAPER_TABLE2_ARCSEC) + f"   RMS {rms(PAPER_TABLE2_ARCSEC):.2f}")
    print("  simulated  " + " ".join(f"{v:>5.1f}" for v in res["absolute"]) + f"   RMS {rms(res['absolute']):.2f}")
    print("P0-7 relative error of a 1-minute RA move, Dec clamped (Sync at each t), arcsec")
    print("  t (h)      " + " ".join(f"{t:>5}" for t in PAPER_TABLE3_T_H))
    print(
        "  paper      " + " ".join(f"{v:>5.1f}" for v in PAPER_TABLE3_ARCSEC) + f"   RMS {rms(PAPER_TABLE3_ARCSEC):.3f}"
    )
    print("  simulated  " + " ".join(f"{v:>5.2f}" for v in res["relative"]) + f"   RMS {rms(res['relative']):.3f}")
    print(
        f'P0-8 flip error at the zenith: simulated RMS {rms(res["flip"]):.1f}" (paper {PAPER_FLIP_RMS_ARCSEC:.0f}", '
        "from backlash this sky model does not have)"
    )
    c = res["correction"]
    print(f"P0-9 correction after a goto at t = {c['t_h']:.0f} h: error {c['before_arcsec']:.1f}\"; "
          f"moved by the measured error -> {c['after_move_arcsec']:.2f}\"; re-Sync and goto -> "
          f"{c['after_resync_arcsec']:.2f}\"")
    p = res["project"]
    print(
        f"the project's variants on the same sky: goto RMS over 24 grid stars {p['absolute_rms_arcsec']:.1f}\", "
        f'1\' RA and Dec offsets RMS {p["relative_rms_arcsec"]:.2f}", both pier sides RMS {p["flip_rms_arcsec"]:.1f}"'
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
