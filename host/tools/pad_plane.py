"""Azimuth-axis verticality from levelling readings around the base (seed 003 P3-1, Table 1).

The telescope's azimuth axis is perpendicular to its base (the oil-pad surface), so the tilt of
the base is the axis's verticality error.  Heights are measured at points around the base - the
paper: a coincidence level (0.01 mm/m) on a straight edge resting on blocks at the middles of
adjacent pads, 800 mm apart, all the way round - and a plane is fitted by least squares; its
angle to the horizontal is the error.

    python -m host.tools pad-plane --heights 0,0,4.8,4.8,4.8,9.6,25.6,25.6,0,4,4,4 --chord 800

heights: micrometres, one per point, in order around the base (equally spaced on a circle);
the circle is given by --radius (mm) or by --chord (mm between adjacent points, as the
paper's 800 mm straight edge); --xy X,Y;... gives the points' positions instead (mm).
--base-diameter (mm, default 4000: the paper's 4 m base) is where the rise is reported.

Reported: the tilt (arcsec), the downhill direction (degrees from point 1, toward point 2),
the plane's rise across the base diameter (um), the residuals (um) and their RMS.
The seed's Table 1 with the chord of 800 mm gives 1.13", a rise of 21.9 um over 4 m
(the paper: 2.1e-2 mm, 1.09"); docs/axis-errors.md has the reading.
"""

from __future__ import annotations

import math

import numpy as np

from host.units import AS_PER_RAD

TABLE1_UM = (0.0, 0.0, 4.8, 4.8, 4.8, 9.6, 25.6, 25.6, 0.0, 4.0, 4.0, 4.0)


def ring(n: int, radius_mm: float) -> np.ndarray:
    """n points equally spaced on a circle, point 1 on +x, counted toward +y."""
    a = 2 * math.pi * np.arange(n) / n
    return np.column_stack([radius_mm * np.cos(a), radius_mm * np.sin(a)])


def radius_from_chord(n: int, chord_mm: float) -> float:
    return chord_mm / (2 * math.sin(math.pi / n))


def fit(heights_um, xy_mm: np.ndarray, base_diameter_mm: float = 4000.0) -> dict:
    """Least-squares plane z = a x + b y + c through the heights (um at points in mm)."""
    h = np.asarray(heights_um, dtype=float)
    if len(h) < 3 or xy_mm.shape != (len(h), 2):
        raise ValueError("a plane needs at least 3 points, each with its height")
    A = np.column_stack([xy_mm[:, 0], xy_mm[:, 1], np.ones(len(h))])
    if np.linalg.matrix_rank(A) < 3:
        raise ValueError("the points lie on a line: the plane's tilt is undetermined")
    (a, b, c), *_ = np.linalg.lstsq(A, h, rcond=None)
    slope = math.hypot(a, b) * 1e-3                     # um per mm -> mm per mm
    resid = h - A @ np.array([a, b, c])
    return {"tilt_arcsec": math.atan(slope) * AS_PER_RAD, "tan_tilt": slope,
            "downhill_deg": (math.degrees(math.atan2(-b, -a)) % 360.0),
            "rise_over_base_um": slope * base_diameter_mm * 1e3, "base_diameter_mm": base_diameter_mm,
            "residuals_um": [round(float(r), 3) for r in resid], "rms_residual_um": float(np.sqrt(np.mean(resid ** 2)))}


def add_arguments(p) -> None:
    p.add_argument("--heights", default=",".join(f"{v:g}" for v in TABLE1_UM),
                   help="heights, um, comma separated, in order around the base (default: seed 003 Table 1)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--radius", type=float, help="radius of the circle of points, mm")
    g.add_argument("--chord", type=float, help="distance between adjacent points, mm (default 800: the paper's "
                                               "straight edge between adjacent pads)")
    g.add_argument("--xy", help="the points' positions instead, mm: X,Y;X,Y;...")
    p.add_argument("--base-diameter", type=float, default=4000.0,
                   help="base diameter the rise is reported over, mm (default 4000)")


def _parse_heights(text: str) -> list[float]:
    out = []
    for i, v in enumerate(text.split(","), 1):
        try:
            out.append(float(v))
        except ValueError:
            raise ValueError(f"--heights: value {i} ({v!r}) is not a number of micrometres") from None
    return out


def run(a) -> dict:
    h = _parse_heights(a.heights)
    if a.xy:
        try:
            xy = np.array([[float(c) for c in pt.split(",")] for pt in a.xy.split(";")])
        except ValueError:
            raise ValueError("--xy: X,Y;X,Y;... in mm") from None
        geometry = "given positions"
    else:
        if a.radius is not None and a.radius <= 0 or a.chord is not None and a.chord <= 0:
            raise ValueError("--radius and --chord are positive lengths in mm")
        r = a.radius if a.radius is not None else radius_from_chord(len(h), a.chord or 800.0)
        xy = ring(len(h), r)
        geometry = f"{len(h)} points on a circle of radius {r:.1f} mm"
    if a.base_diameter <= 0:
        raise ValueError("--base-diameter is a positive length in mm")
    res = fit(h, xy, a.base_diameter)
    res.update({"heights_um": h, "geometry": geometry})
    return res


def report(r: dict) -> str:
    return "\n".join([
        f"base plane from {len(r['heights_um'])} heights ({r['geometry']}):",
        f"  tilt {r['tilt_arcsec']:.2f}\" (tan {r['tan_tilt']:.3e}), downhill toward {r['downhill_deg']:.1f} deg "
        f"(from point 1 toward point 2)",
        f"  rise across the {r['base_diameter_mm']:.0f} mm base: {r['rise_over_base_um']:.1f} um",
        f"  residuals (um): {' '.join(f'{v:+.1f}' for v in r['residuals_um'])}; RMS {r['rms_residual_um']:.2f} um",
        "  = the azimuth-axis verticality error (the axis stands perpendicular to the base)"])


def table1(chord_mm: float | None = 800.0) -> dict:
    """Seed 003 Table 1 as the paper measured it."""
    import argparse
    return run(argparse.Namespace(heights=",".join(map(str, TABLE1_UM)), radius=None, chord=chord_mm, xy=None,
                                  base_diameter=4000.0))
