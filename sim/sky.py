"""The simulated sky: where a real, imperfect telescope points, and a plate solver that says so.

``MountErrors`` holds the physical errors of a mount (arcsec): index errors,
collimation, axis non-perpendicularity, polar-axis misalignment (equatorial)
or azimuth-axis tilt beta toward azimuth gamma and altitude-axis tilt alpha
(alt-az, seed 003), tube flexure, and the difference between the air the
bridge assumes and the real one (refraction).  ``Sky.tube_observed`` builds
the pointing direction *rigorously* with rotation matrices from the true axis
angles, so the pointing model in host/pointing (linearised TPOINT terms) is
tested against geometry it did not come from.

Defaults: an uncorrected German mount, Synced once on one star, points to
about 15.7" RMS over the sky above 20 deg altitude (seed 000 measured 15.71").
``PlateSolver`` returns the true topocentric apparent place of the optical
axis plus Gaussian noise, as astrometry of a frame would.
"""

from __future__ import annotations

import datetime as dt
import math
import random
from dataclasses import dataclass, replace

import erfa
import numpy as np

from host.astro.astrometry import Astrometry, Site
from host.pointing.axis_chain import rotation as _rot
from host.pointing.axis_chain import tube as _tube

AS2R = math.pi / (180 * 3600)


@dataclass
class MountErrors:
    # equatorial (German)
    ih: float = 0.0                  # RA-axis encoder zero, arcsec of axis angle
    id: float = 0.0                  # Dec-axis encoder zero
    ch: float = 8.0                  # collimation: tube not perpendicular to the Dec axis
    np: float = 5.0                  # Dec axis not perpendicular to the polar axis
    ma: float = 15.0                 # polar axis turned about the vertical (pole moves 15 cos(lat) ")
    me: float = -10.0                # polar axis below the pole
    tf: float = 6.0                  # tube flexure, droop = tf * sin(zenith distance)
    # alt-azimuth (seed 003)
    ia: float = 0.0
    ie: float = 0.0
    ca: float = 0.0
    alpha: float = 0.0               # altitude axis tilted from perpendicular to the azimuth axis
    beta: float = 0.0                # azimuth axis tilted from the vertical ...
    gamma_deg: float = 0.0           # ... toward this azimuth (from north through east)
    # the air: true minus what the bridge assumes
    pressure_error_hpa: float = 3.0
    temperature_error_c: float = -1.0

    @classmethod
    def none(cls) -> MountErrors:
        return cls(ch=0, np=0, ma=0, me=0, tf=0, pressure_error_hpa=0, temperature_error_c=0)




def _droop(v: np.ndarray, zenith: np.ndarray, tf: float) -> np.ndarray:
    """Tube flexure: the optical axis sags toward the horizon by tf * sin(zenith distance)."""
    cz = float(zenith @ v)
    u = zenith - cz * v
    n = np.linalg.norm(u)
    if n < 1e-12 or tf == 0:
        return v
    eps = tf * math.sqrt(max(0.0, 1 - cz * cz))
    return v * math.cos(eps) - (u / n) * math.sin(eps)


class Sky:
    """True pointing of a mount with these errors at a site whose real air differs from the assumed."""

    def __init__(self, site: Site, errors: MountErrors | None = None, mount: str = "equatorial"):
        self.errors = errors or MountErrors()
        self.mount = mount
        self.assumed_site = site
        e = self.errors
        self.true_site = replace(site, pressure_hpa=site.pressure_hpa + e.pressure_error_hpa,
                                 temperature_c=site.temperature_c + e.temperature_error_c)
        self.true_astro = Astrometry(self.true_site)
        self.lat = math.radians(site.latitude_deg)

    def tube_observed(self, a1: float, a2: float) -> tuple[float, float]:
        """True axis angles (rad) -> observed (refracted) HA and Dec the optical axis points at (rad)."""
        e = self.errors
        lat = self.lat
        if self.mount == "equatorial":
            # frame: x = (HA 0, Dec 0), y = east (HA -6h), z = north celestial pole
            t = _tube(0.0, a2 + e.id * AS2R, e.np * AS2R, e.ch * AS2R)
            h = a1 + e.ih * AS2R
            v = np.array([[math.cos(h), math.sin(h), 0], [-math.sin(h), math.cos(h), 0], [0, 0, 1]]) @ t
            zen = np.array([math.cos(lat), 0.0, math.sin(lat)])
            v = _rot(zen, e.ma * AS2R) @ (_rot(np.array([0.0, 1.0, 0.0]), -e.me * AS2R) @ v)
            v = _droop(v, zen, e.tf * AS2R)
            return math.atan2(-v[1], v[0]), math.asin(max(-1.0, min(1.0, v[2])))
        # alt-az: frame x = north, y = east, z = up
        t = _tube(0.0, a2 + e.ie * AS2R, e.alpha * AS2R, e.ca * AS2R)
        a = a1 + e.ia * AS2R
        v = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]]) @ t
        g = math.radians(e.gamma_deg)
        v = _rot(np.array([-math.sin(g), math.cos(g), 0.0]), e.beta * AS2R) @ v
        v = _droop(v, np.array([0.0, 0.0, 1.0]), e.tf * AS2R)
        az = math.atan2(v[1], v[0])
        alt = math.asin(max(-1.0, min(1.0, v[2])))
        ha, dec = erfa.ae2hd(az, alt, lat)
        return float(ha), float(dec)

    def tube_apparent(self, a1: float, a2: float, when: dt.datetime) -> tuple[float, float]:
        """Topocentric apparent RA/Dec (rad) of the star on the optical axis, in the true air."""
        ha, dec = self.tube_observed(a1, a2)
        return self.true_astro.observed_hd_to_apparent(ha, dec, when)

    def star_observed_assumed(self, ra: float, dec: float, when: dt.datetime) -> tuple[float, float]:
        """A star's observed HA/Dec as the bridge computes it (its assumed air)."""
        _, _, ha, d = Astrometry(self.assumed_site).apparent_to_observed(ra, dec, when)
        return ha, d


def board_axes(board) -> tuple[float, float]:
    """A simulated board's true axis angles (rad): reference angle + the servo model's axis angle,
    the frame the host's axis angles (zero + X * 360 deg / P_rev) are calibrated to."""
    out = []
    for name in ("ra", "dec"):
        ref_arcsec = getattr(board, f"{name}_sim").profile["ref_angle_mdeg"] * 3.6
        out.append((ref_arcsec + board.true_angle_arcsec(name)) * AS2R)
    return out[0], out[1]


@dataclass
class PlateSolver:
    """A stand-in for astrometry of a frame: the true place of the field centre plus noise."""
    sky: Sky
    noise_arcsec: float = 0.2        # per coordinate, on the sky
    seed: int = 5

    def __post_init__(self):
        self.rng = random.Random(self.seed)

    def solve(self, a1: float, a2: float, when: dt.datetime) -> tuple[float, float]:
        ra, dec = self.sky.tube_apparent(a1, a2, when)
        n = self.noise_arcsec * AS2R
        return (ra + self.rng.gauss(0, n) / max(1e-6, math.cos(dec))) % (2 * math.pi), dec + self.rng.gauss(0, n)


def centred_axes(sky: Sky, ra: float, dec: float, when: dt.datetime, first: tuple[float, float],
                 side_of_axes, axes_for) -> tuple[float, float]:
    """The true axis angles that put a star on the optical axis, starting from a first guess:
    what an observer reaches by re-centring on a plate-solved frame (Newton steps on the
    bridge's own sky -> axis mapping)."""
    a1, a2 = first
    side = side_of_axes(a2)
    _, _, ha_t, dec_t = Astrometry(sky.assumed_site).apparent_to_observed(ra, dec, when)
    want = axes_for(ha_t, dec_t, side) if sky.mount == "equatorial" else None
    for _ in range(8):
        r, d = sky.tube_apparent(a1, a2, when)
        h, dd = sky.star_observed_assumed(r, d, when)
        if sky.mount == "equatorial":
            got = axes_for(h, dd, side)
            e1, e2 = want[0] - got[0], want[1] - got[1]
        else:
            az_w, alt_w = erfa.hd2ae(ha_t, dec_t, sky.lat)
            az_g, alt_g = erfa.hd2ae(h, dd, sky.lat)
            e1, e2 = az_w - az_g, alt_w - alt_g
        e1 = (e1 + math.pi) % (2 * math.pi) - math.pi
        a1, a2 = a1 + e1, a2 + e2
        if abs(e1) + abs(e2) < 1e-11:
            break
    return a1, a2
