"""Options and values several tools share: the observing site, and UTC instants given as ISO text."""

from __future__ import annotations

import datetime as dt

from host.astro.astrometry import Site


def add_site_arguments(p, what: str = "") -> None:
    """--lat / --lon / --elev (degrees, degrees, metres), default the Crimean Astrophysical Observatory."""
    p.add_argument("--lat", type=float, default=Site.latitude_deg, help=f"site latitude, degrees north{what}")
    p.add_argument("--lon", type=float, default=Site.longitude_deg, help="site longitude, degrees east")
    p.add_argument("--elev", type=float, default=Site.elevation_m, help="site elevation, m")


def site_of(a) -> Site:
    """The checked Site of add_site_arguments' options (a ValueError names a value out of range)."""
    site = Site(latitude_deg=a.lat, longitude_deg=a.lon, elevation_m=a.elev)
    site.validate()
    return site


def utc(text: str, what: str) -> dt.datetime:
    """An ISO time as an aware UTC datetime (no zone: UTC); a bad one named with its option."""
    try:
        t = dt.datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise ValueError(f"{what} {text!r}: not an ISO time (e.g. 2005-03-10T22:00:00Z)") from None
    return t if t.tzinfo else t.replace(tzinfo=dt.UTC)
