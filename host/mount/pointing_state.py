"""The bridge's pointing model: points from Syncs, the fitted model, and their persistence.

How a Sync works with a model (docs/pointing.md):
  * the first Sync (no points yet), a Sync in ``sync_mode = "zero"``, and the
    first Sync after a board restart *re-zero* the board (seed 000 P0-3): its
    eq (12) constants are set so that the axes read the model's demand for
    that star; existing points are moved into the new zero's frame;
  * every other Sync *adds a point* (the star's observed place, the axes'
    reading) and refits, without touching the board: the model, not the zero,
    absorbs the error, so earlier points stay valid.
Points are stored with the board zero constants (mas) they were read under;
when the board's zero changes (re-zero, restart) they are shifted into the
new frame, so a point always describes the same physical axis angle.
"""

from __future__ import annotations

import json
import logging
import math
import os
from dataclasses import asdict

from host.pointing.geometry import AS2R
from host.pointing.model import Fit, Point, PointingModel

log = logging.getLogger("skyaxis.pointing")
MAS2R = AS2R / 1000
FORMAT = "skyaxis-bridge-pointing/1"
SYNC_MODES = ("model", "zero")


class PointingState:
    def __init__(self, lat_deg: float, path: str | None = None, mount: str = "equatorial"):
        self.path = path
        self.model = PointingModel(mount, lat_deg)
        self.points: list[Point] = []
        self.points_zero_mas: tuple[int, int] | None = None   # board zero (RA, Dec) of the points
        self.sync_mode = "model"
        self.needs_rezero = False
        if path and os.path.exists(path):
            try:
                self._load(path)
            except (OSError, ValueError, KeyError, TypeError) as e:
                log.warning("pointing model %s unreadable (%s): starting without one", path, e)

    # ---- points and the board frame ----

    def to_frame(self, zero_mas: tuple[int, int], ours: bool = False) -> None:
        """Shift the points into the frame of the board's current zero constants.

        ours: the bridge changed the zero itself (a re-zeroing Sync); otherwise the
        board did (a restart resets it to the profile's reference), and the next
        Sync must re-zero to take up the new power-on calibration's offset."""
        if self.points_zero_mas is None or tuple(zero_mas) == tuple(self.points_zero_mas):
            self.points_zero_mas = tuple(zero_mas)
            return
        if not ours and self.points:
            self.needs_rezero = True
            log.warning("the board's zero constants changed (restart?): the pointing model's points are "
                        "moved to the new frame; the next Sync re-zeroes")
        d1 = (zero_mas[0] - self.points_zero_mas[0]) * MAS2R
        d2 = (zero_mas[1] - self.points_zero_mas[1]) * MAS2R
        self.points = [Point(p.ha, p.dec, p.axis1 + d1, p.axis2 + d2, p.when, p.label) for p in self.points]
        self.points_zero_mas = tuple(zero_mas)

    def wants_rezero(self) -> bool:
        return self.sync_mode == "zero" or not self.points or self.needs_rezero

    def add(self, point: Point) -> Fit:
        """Add a point and refit; if the refit refuses the new set (ValueError), the point is not
        kept and the model is the one before."""
        self.points.append(point)
        try:
            return self.refit()
        except ValueError:
            self.points.pop()
            self.refit()
            raise

    def remove(self, index: int) -> Fit | None:
        """Remove point number index (0-based, in the order of skyaxis:pointing's list) and refit."""
        if not 0 <= index < len(self.points):
            raise ValueError(f"point {index}: the model has {len(self.points)} points (0..{len(self.points) - 1})")
        self.points.pop(index)
        return self.refit()

    def refit(self) -> Fit | None:
        if not self.points:
            self.model.clear()
            self.save()
            return None
        f = self.model.fit(self.points)
        log.info("pointing model: %d points (%d used), terms %s, RMS %.2f\"", f.n_points, f.n_used,
                 " ".join(f"{n}={c:+.1f}" for n, c in f.coef_arcsec.items()), f.rms_arcsec)
        self.save()
        return f

    def clear(self) -> None:
        self.points = []
        self.points_zero_mas = None
        self.model.clear()
        self.save()

    def set_terms(self, names: list[str]) -> Fit | None:
        from host.pointing.terms import lookup
        lookup(names)
        self.model.requested = [n.strip().upper() for n in names]
        return self.refit()

    def set_terms_checked(self, names: list[str]) -> Fit | None:
        """set_terms for a client: an unknown term is the client's error, named."""
        from host.mount import errors as E
        try:
            return self.set_terms(names)
        except ValueError as e:
            raise E.InvalidValue(str(e)) from None

    def set_sync_mode(self, mode: str) -> None:
        """'model': a Sync adds a point to the model; 'zero': a Sync re-zeroes the board."""
        from host.mount import errors as E
        if mode not in ("model", "zero"):
            raise E.InvalidValue(f"sync mode {mode!r}: 'model' (Syncs add points) or 'zero' "
                                 "(Syncs re-zero the board)")
        self.sync_mode = mode
        self.save()

    def summary(self) -> dict:
        """What the published state carries: the points, the fit, the Sync mode."""
        f = self.model.fit_result
        return {"points": len(self.points), "sync_mode": self.sync_mode, "needs_rezero": self.needs_rezero,
                "requested_terms": list(self.model.requested), "terms": list(f.terms) if f else [],
                "rms_arcsec": f.rms_arcsec if f else None}

    def report(self) -> dict:
        f = self.model.fit_result
        return {"points": len(self.points), "sync_mode": self.sync_mode, "needs_rezero": self.needs_rezero,
                "point_list": [{"index": i, "ha_deg": round(math.degrees(p.ha), 5),
                                "dec_deg": round(math.degrees(p.dec), 5), "when": p.when, "label": p.label}
                               for i, p in enumerate(self.points)],
                "requested_terms": self.model.requested, "fit": asdict(f) if f else None}

    # ---- persistence ----

    def save(self) -> None:
        if not self.path:
            return
        d = {"format": FORMAT, "model": self.model.to_dict(), "points": [asdict(p) for p in self.points],
             "points_zero_mas": self.points_zero_mas, "sync_mode": self.sync_mode}
        tmp = self.path + ".new"
        os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(d, f, indent=1)
        os.replace(tmp, self.path)

    def _load(self, path: str) -> None:
        with open(path, encoding="utf-8") as f:
            d = json.load(f)
        if d.get("format") != FORMAT:
            raise ValueError(f"format {d.get('format')!r}, expected {FORMAT!r}")
        self.model = PointingModel.from_dict(d["model"])
        self.points = [Point(**p) for p in d["points"]]
        z = d.get("points_zero_mas")
        self.points_zero_mas = tuple(z) if z else None
        self.sync_mode = d.get("sync_mode", "model")

    def import_points(self, path: str) -> int:
        """Add points from a points file (host.tools pointing-model format), in the current frame."""
        from host.pointing.points_file import read_points
        pts = read_points(path)
        self.points.extend(pts)
        self.refit()
        return len(pts)
