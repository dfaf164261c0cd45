"""Where the telescope may point: horizon profile, overhead limit, meridian limits (docs/limits.md).

Owns ``Horizon`` (altitude by azimuth, from a file: one "azimuth altitude" pair of
degrees per line, linear between points, wrapping at north) and ``Limits``:
  * the horizon (the profile, or a flat minimum altitude) and an overhead limit
    (highest altitude: the zenith blind spot of an alt-az mount, a pier or a
    dome rib) -- checked on every goto target and, while tracking, ahead of
    the pointing by ``lead_s`` so that tracking stops before the limit, not
    after it;
  * the meridian limits of a German equatorial: on the flipped side (looking
    east, axis HA = HA + 12 h) the mount may track at most ``past_deg`` past the
    meridian; on the normal side (looking west, axis HA = HA) it may point at
    most ``before_deg`` before it.  Both are bounds of the RA axis angle, so the
    board enforces them itself (run-time software limits, Modbus command 25):
    they hold with the host silent, and a tracking axis stops at them with
    braking started early enough (the firmware's stop-distance cap).
Every refusal says which limit, where, and by how much.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from host.mount import errors as E


class AboveLimit(E.InvalidValue):
    """A target above the overhead limit (LX200 :MS# answers '2' for it)."""


@dataclass
class Horizon:
    az_deg: list = field(default_factory=list)
    alt_deg: list = field(default_factory=list)
    source: str = ""

    @classmethod
    def parse(cls, text: str, source: str = "") -> Horizon:
        pts = []
        for n, line in enumerate(text.splitlines(), start=1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.replace(",", " ").replace(";", " ").split()
            try:
                az, alt = float(parts[0]), float(parts[1])
            except (IndexError, ValueError):
                raise ValueError(f"{source or 'horizon'}:{n}: expected 'azimuth altitude' in degrees, "
                                 f"got {line!r}") from None
            if len(parts) > 2:
                raise ValueError(f"{source or 'horizon'}:{n}: two numbers per line (azimuth altitude), got {line!r}")
            if not (0 <= az <= 360 and -10 <= alt <= 90):
                raise ValueError(f"{source or 'horizon'}:{n}: azimuth {az} must be 0..360 and altitude {alt} "
                                 "-10..90 degrees")
            pts.append((az % 360, alt))
        if not pts:
            raise ValueError(f"{source or 'horizon'}: no 'azimuth altitude' points")
        pts.sort()
        for (a1, _), (a2, _) in zip(pts, pts[1:]):
            if a1 == a2:
                raise ValueError(f"{source or 'horizon'}: azimuth {a1} given twice")
        return cls([p[0] for p in pts], [p[1] for p in pts], source)

    @classmethod
    def load(cls, path: str) -> Horizon:
        with open(path, encoding="utf-8") as f:
            return cls.parse(f.read(), path)

    def alt_at(self, az_deg: float) -> float:
        az = az_deg % 360
        a, h = self.az_deg, self.alt_deg
        if len(a) == 1:
            return h[0]
        # wrap: the segment from the last point through north to the first
        for i in range(len(a)):
            a1, a2 = a[i - 1], a[i]
            h1, h2 = h[i - 1], h[i]
            span = (a2 - a1) % 360
            off = (az - a1) % 360
            if off <= span:
                return h1 + (h2 - h1) * (off / span if span else 0.0)
        return h[0]


@dataclass
class Limits:
    min_alt_deg: float = 0.0
    horizon: Horizon | None = None
    max_alt_deg: float = 90.0
    meridian_past_deg: float | None = None     # flipped side: HA at most this past the meridian
    meridian_before_deg: float | None = None   # normal side: HA at least -this
    lead_s: float = 2.0                           # how far ahead tracking is checked

    def validate(self) -> None:
        if not -10 <= self.min_alt_deg <= 89:
            raise ValueError(f"minimum altitude {self.min_alt_deg} deg out of range -10..89")
        if not self.min_alt_deg < self.max_alt_deg <= 90:
            raise ValueError(f"overhead limit {self.max_alt_deg} deg must be above the minimum altitude "
                             f"{self.min_alt_deg} and at most 90")
        for name, v in (("meridian past", self.meridian_past_deg), ("meridian before", self.meridian_before_deg)):
            if v is not None and not -15 <= v <= 75:
                raise ValueError(f"{name} limit {v} deg out of range -15..75 degrees of hour angle")

    def floor_deg(self, az_deg: float) -> float:
        h = self.horizon.alt_at(az_deg) if self.horizon else -90.0
        return max(self.min_alt_deg, h)

    def check_altaz(self, az_deg: float, alt_deg: float, what: str = "target") -> None:
        floor = self.floor_deg(az_deg)
        if alt_deg < floor:
            src = (f"the horizon profile ({self.horizon.source})" if self.horizon and
                   self.horizon.alt_at(az_deg) >= self.min_alt_deg else "the minimum altitude")
            raise E.BelowHorizon(f"{what} at azimuth {az_deg % 360:.1f} deg, altitude {alt_deg:.2f} deg is "
                                 f"{floor - alt_deg:.3f} deg below {src}: {floor:.2f} deg there")
        if alt_deg > self.max_alt_deg:
            raise AboveLimit(f"{what} altitude {alt_deg:.2f} deg is above the overhead limit "
                             f"{self.max_alt_deg:.2f} deg")

    def violation(self, az_deg: float, alt_deg: float) -> str | None:
        try:
            self.check_altaz(az_deg, alt_deg, "the pointing")
        except E.InvalidValue as e:
            return str(e)
        return None

    def ra_axis_window_rad(self) -> tuple[float, float] | None:
        """The meridian limits as bounds of the RA axis angle (axis HA), radians, or None."""
        if self.meridian_past_deg is None and self.meridian_before_deg is None:
            return None
        lo = -math.radians(self.meridian_before_deg) if self.meridian_before_deg is not None else None
        hi = math.pi + math.radians(self.meridian_past_deg) if self.meridian_past_deg is not None else None
        return lo, hi

    def report(self) -> dict:
        return {"min_alt_deg": self.min_alt_deg, "max_alt_deg": self.max_alt_deg,
                "horizon": None if not self.horizon else {"source": self.horizon.source,
                                                          "points": list(zip(self.horizon.az_deg,
                                                                             self.horizon.alt_deg))},
                "meridian_past_deg": self.meridian_past_deg, "meridian_before_deg": self.meridian_before_deg}
