"""Pointing-model terms: each maps axis angles to a small axis correction.

A term is a named basis function f(H, D) -> (d1, d2) in the mount's *axis*
coordinates, radians of axis angle per radian of coefficient:

  equatorial (German): axis 1 = RA axis angle as an hour angle H, axis 2 = Dec
    axis angle D (on the flipped side D = 180 deg - Dec and H = HA + 12 h);
  alt-azimuth: axis 1 = azimuth A (from north through east), axis 2 = altitude E.

Writing the terms in axis coordinates (not sky coordinates) is what makes the
flip of a German mount come out right by itself: collimation and axis
non-perpendicularity change sign on the sky with the pier side because sec D
and tan D do, while polar-axis misalignment keeps its sky form (checked in
tests/host/pointing).  The model is

    axis demand = ideal axis angles of the observed place + sum_k c_k f_k(axis)

so a positive coefficient adds to the demand.  The names and functional forms
are TPOINT's (P. T. Wallace); the overall sign of each is this convention's.

Seed 002's K0..K7 (eqs 10-11, written in azimuth A and zenith distance Z, with
A from the south as the paper's "northern zone" rule implies) are a term set
of their own for alt-az mounts; they duplicate IA, NPAE, CA, IE, TF in other
names, so a model uses one set or the other.  A term native to the other
frame (K terms on an equatorial mount) is converted through the local Jacobian
of ERFA's hd <-> ae transform (``host.pointing.model``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

EQ, ALTAZ = "equatorial", "altaz"


@dataclass(frozen=True)
class Term:
    name: str
    frame: str                       # EQ or ALTAZ: the coordinates f is written in
    meaning: str
    f: Callable                      # f(a1, a2, ctx) -> (d1, d2); ctx: Ctx


@dataclass
class Ctx:
    """What a term may need beyond its own two axis angles (radians)."""
    lat: float
    ha: float = 0.0                  # observed sky position (for the K terms)
    dec: float = 0.0
    az: float = 0.0
    alt: float = 0.0
    pa: float = 0.0                  # parallactic angle


def _sec(x):
    return 1.0 / math.cos(x)


# ---- equatorial (TPOINT) ----
_EQ = [
    Term("IH", EQ, "index error in hour angle", lambda h, d, c: (1.0, 0.0)),
    Term("ID", EQ, "index error in declination", lambda h, d, c: (0.0, 1.0)),
    Term("CH", EQ, "collimation error (east-west)", lambda h, d, c: (_sec(d), 0.0)),
    Term("NP", EQ, "non-perpendicularity of the HA and Dec axes", lambda h, d, c: (math.tan(d), 0.0)),
    Term("MA", EQ, "polar axis misaligned in azimuth",
         lambda h, d, c: (-math.cos(h) * math.tan(d), math.sin(h))),
    Term("ME", EQ, "polar axis misaligned in elevation",
         lambda h, d, c: (math.sin(h) * math.tan(d), math.cos(h))),
    Term("TF", EQ, "tube flexure (Hooke's law, sin of zenith distance)",
         lambda h, d, c: (math.cos(c.lat) * math.sin(h) * _sec(d),
                          math.cos(c.lat) * math.cos(h) * math.sin(d) - math.sin(c.lat) * math.cos(d))),
    Term("FO", EQ, "fork flexure", lambda h, d, c: (0.0, math.cos(h))),
    Term("DAF", EQ, "declination-axis flexure",
         lambda h, d, c: (-(math.cos(c.lat) * math.cos(h) + math.sin(c.lat) * math.tan(d)), 0.0)),
    Term("HHSH", EQ, "harmonic: HA error in sin H", lambda h, d, c: (math.sin(h), 0.0)),
    Term("HHCH", EQ, "harmonic: HA error in cos H", lambda h, d, c: (math.cos(h), 0.0)),
    Term("HDSH", EQ, "harmonic: Dec error in sin H", lambda h, d, c: (0.0, math.sin(h))),
]

# ---- alt-azimuth (TPOINT) ----
_AZ = [
    Term("IA", ALTAZ, "index error in azimuth", lambda a, e, c: (1.0, 0.0)),
    Term("IE", ALTAZ, "index error in elevation", lambda a, e, c: (0.0, 1.0)),
    Term("CA", ALTAZ, "collimation error (left-right)", lambda a, e, c: (_sec(e), 0.0)),
    Term("NPAE", ALTAZ, "non-perpendicularity of the azimuth and elevation axes (seed 003's alpha)",
         lambda a, e, c: (math.tan(e), 0.0)),
    # a rotation of the azimuth axis about the east-west line (AN) or the north-south line (AW):
    # seed 003's beta at direction gamma is AN = beta cos(gamma), AW = beta sin(gamma)
    Term("AN", ALTAZ, "azimuth axis tilted toward north", lambda a, e, c: (math.sin(a) * math.tan(e), math.cos(a))),
    Term("AW", ALTAZ, "azimuth axis tilted toward west",
         lambda a, e, c: (-math.cos(a) * math.tan(e), math.sin(a))),
    Term("TFA", ALTAZ, "tube flexure (cos of elevation)", lambda a, e, c: (0.0, math.cos(e))),
]


# ---- seed 002 eqs (10)-(11): dA, dZ with A_p from the south; dE = -dZ ----
def _k3(a, e, c):
    ap = a + math.pi
    return (-math.sin(ap) * math.tan(e), -math.cos(ap))


def _k4(a, e, c):
    ap = a + math.pi
    return (math.cos(c.dec) * math.cos(c.pa) * _sec(e), -math.cos(c.lat) * math.sin(ap))


_K = [
    Term("K0", ALTAZ, "seed 002 A_0: zero point in azimuth", lambda a, e, c: (1.0, 0.0)),
    Term("K1", ALTAZ, "seed 002 L: horizontal-axis tilt (1/tg Z)", lambda a, e, c: (math.tan(e), 0.0)),
    Term("K2", ALTAZ, "seed 002 k: collimation (1/sin Z)", lambda a, e, c: (_sec(e), 0.0)),
    Term("K3", ALTAZ, "seed 002 F: latitude error of the vertical axis", _k3),
    Term("K4", ALTAZ, "seed 002 dS: hour-angle correction", _k4),
    Term("K5", ALTAZ, "seed 002 Z_0: zero point in zenith distance", lambda a, e, c: (0.0, -1.0)),
    Term("K6", ALTAZ, "seed 002 d: horizontal tube flexure (sin Z)", lambda a, e, c: (0.0, -math.cos(e))),
    Term("K7", ALTAZ, "seed 002 d_1: vertical tube flexure (cos Z)", lambda a, e, c: (0.0, -math.sin(e))),
]

TERMS = {t.name: t for t in _EQ + _AZ + _K}

# default term sets per mount type; "seed002" is the paper's 8-term model
TERM_SETS = {
    "equatorial": ["IH", "ID", "CH", "NP", "MA", "ME", "TF", "FO", "DAF"],
    "equatorial-harmonics": ["IH", "ID", "CH", "NP", "MA", "ME", "TF", "FO", "DAF", "HHSH", "HHCH", "HDSH"],
    "altaz": ["IA", "IE", "CA", "NPAE", "AN", "AW", "TFA"],
    "seed002": ["K0", "K1", "K2", "K3", "K4", "K5", "K6", "K7"],
}

# never dropped by term selection: the zero points
ALWAYS = {"IH", "ID", "IA", "IE", "K0", "K5"}


def lookup(names) -> list[Term]:
    out = []
    for n in names:
        key = n.strip().upper()
        if key not in TERMS:
            raise ValueError(f"unknown pointing term {n!r}; known: {', '.join(TERMS)}")
        out.append(TERMS[key])
    return out
