"""The console's sky: bright stars of date, star names, and what a typed target means.

Stars come from Hipparcos 2 (``host/catalog/hipparcos.py``), names from the IAU-style list the
Skyfield package ships (``skyfield.named_stars``: ~100 proper names keyed by HIP number).  Every
place handed to the page or to a goto is *apparent of date* (geocentric, ERFA atci13), the
equatorial system the Alpaca telescope declares (EquatorialSystem = topocentric/JNow), so the
page's chart, the mount's reported RA/Dec and a goto all live in one frame.
"""

from __future__ import annotations

import datetime as dt
import difflib
import math
import re
from functools import lru_cache

from host.astro.astrometry import apparent_of_icrs

J2000, JNOW = "J2000", "JNow"


@lru_cache(maxsize=1)
def _names() -> dict[str, tuple[str, int]]:
    """{folded name: (display name, HIP number)}; folded = lower case without spaces."""
    from skyfield.named_stars import named_star_dict
    return {_fold(n): (n, int(h)) for n, h in named_star_dict.items()}


def _fold(s: str) -> str:
    return re.sub(r"[\s_\-']", "", s).lower()


@lru_cache(maxsize=1)
def _index_of_hip() -> dict[int, int]:
    from host.catalog.hipparcos import hipparcos
    return {int(h): i for i, h in enumerate(hipparcos()["hip"])}


def _apparent(i, when: dt.datetime):
    from host.catalog.hipparcos import hipparcos
    c = hipparcos()
    return apparent_of_icrs(c["ra"][i], c["dec"][i], when, c["pmra"][i], c["pmde"][i])


def bright_stars(when: dt.datetime, mag_limit: float = 5.0) -> list[list]:
    """Stars brighter than mag_limit (Hp) as [RA h, Dec deg, mag, name or ""], apparent of date,
    brightest first."""
    import numpy as np

    from host.catalog.hipparcos import hipparcos
    c = hipparcos()
    idx = np.nonzero(c["mag"] < mag_limit)[0]
    idx = idx[np.argsort(c["mag"][idx])]
    ra, dec = _apparent(idx, when)
    name_of = {h: n for n, h in _names().values()}
    return [[round(float(r) * 12 / math.pi, 6), round(math.degrees(float(d)), 5), round(float(c["mag"][i]), 2),
             name_of.get(int(c["hip"][i]), "")] for r, d, i in zip(ra, dec, idx)]


# ---- what a typed target means ----

def _sexagesimal(text: str, what: str) -> float:
    """'18 36 56.3', '18h36m56.3s', '18:36:56.3', '+38d47\'01"', '-5°', '18.6156' -> a number."""
    t = re.sub(r"[hdm°:'′]", " ", text.strip().lower())
    t = re.sub(r"[s\"″]$", "", t.strip()).replace('"', " ")
    toks = t.split()
    if not 1 <= len(toks) <= 3 or not all(re.match(r"^[+-]?\d+(\.\d*)?$|^[+-]?\.\d+$", x) for x in toks) \
            or any(x[0] in "+-" for x in toks[1:]):
        raise ValueError(f"{what} {text!r} is not a number nor h m s / d m s")
    sign = -1.0 if toks[0].startswith("-") else 1.0
    v = abs(float(toks[0]))
    for part, scale in zip(toks[1:], (60.0, 3600.0)):
        if float(part) >= 60:
            raise ValueError(f"{what} {text!r}: minutes and seconds must be below 60")
        v += float(part) / scale
    return sign * v


def _split_coordinates(text: str):
    """'18 36 56.3 +38 47 01', '18h36m56s +38d47m', '18:36:56 38:47:01', '18.6156 38.78', or a comma
    between the two: (RA text, Dec text); None when the text is not coordinates (a name)."""
    t = text.strip()
    if not re.match(r"^[\d+\-.]", t):
        return None
    if "," in t:
        a, _, b = t.partition(",")
        return a.strip(), b.strip()
    toks = t.split()
    if len(toks) == 2:
        return toks[0], toks[1]
    if len(toks) in (4, 6) and all(re.match(r"^[+-]?[\d.]+$", x) for x in toks):
        return " ".join(toks[:len(toks) // 2]), " ".join(toks[len(toks) // 2:])
    for k in range(1, len(toks)):
        if toks[k][0] in "+-":
            return " ".join(toks[:k]), " ".join(toks[k:])
    raise ValueError(f"cannot tell RA from Dec in {text!r}: put a comma between them")


def resolve(text: str, when: dt.datetime, equinox: str = J2000) -> dict:
    """A star name ('Vega', 'alpha lyrae' is not a name), 'HIP 91262' or coordinates (RA hours,
    Dec degrees; decimal or sexagesimal; J2000 or JNow) -> the place to slew to, apparent of date:
    {"name", "ra_h", "dec_deg", "source"}.  Coordinates out of range are passed on unchanged for
    the telescope to refuse with its own message (the console validates nothing the mount does)."""
    if equinox not in (J2000, JNOW):
        raise ValueError(f"equinox {equinox!r}: {J2000} or {JNOW}")
    t = text.strip()
    if not t:
        raise ValueError("no target: type a star name (e.g. Vega), HIP 91262, or RA Dec")
    m = re.match(r"^hip\s*(\d+)$", t, re.I)
    if m:
        hip = int(m.group(1))
        i = _index_of_hip().get(hip)
        if i is None:
            raise ValueError(f"HIP {hip} is not in the Hipparcos catalogue")
        return _star(i, f"HIP {hip}", when)
    hit = _names().get(_fold(t))
    if hit is not None:
        name, hip = hit
        return _star(_index_of_hip()[hip], name, when)
    parts = _split_coordinates(t)
    if parts is None:
        near = difflib.get_close_matches(_fold(t), list(_names()), n=3, cutoff=0.6)
        hint = f" (did you mean {', '.join(_names()[n][0] for n in near)}?)" if near else ""
        raise ValueError(f"no star named {t!r} in the catalogue{hint}; or give RA Dec, e.g. 18 36 56 +38 47 01")
    ra_h = _sexagesimal(parts[0], "RA")
    dec_deg = _sexagesimal(parts[1], "Dec")
    out = {"name": f"RA {parts[0]} Dec {parts[1]} ({equinox})", "ra_h": ra_h, "dec_deg": dec_deg,
           "source": equinox}
    if equinox == J2000 and 0 <= ra_h < 24 and -90 <= dec_deg <= 90:
        r, d = apparent_of_icrs(math.radians(ra_h * 15), math.radians(dec_deg), when)
        out["ra_h"], out["dec_deg"] = float(r) * 12 / math.pi, math.degrees(float(d))
    return out


def _star(i: int, name: str, when: dt.datetime) -> dict:
    from host.catalog.hipparcos import hipparcos
    r, d = _apparent(i, when)
    return {"name": name, "ra_h": float(r) * 12 / math.pi, "dec_deg": math.degrees(float(d)),
            "mag": float(hipparcos()["mag"][i]), "source": "Hipparcos 2"}
