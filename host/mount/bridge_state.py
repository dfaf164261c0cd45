"""What the bridge keeps across its own restarts and the board's: the park position and the site
(a JSON file, replaced atomically)."""

from __future__ import annotations

import json
import logging
import os
from dataclasses import dataclass, field

log = logging.getLogger("skyaxis.mount")


@dataclass
class BridgeState:
    park_ha_axis_mas: int | None = None      # the park position as axis angles: it survives a
    park_dec_axis_mas: int | None = None     # new calibration (the machine coordinates do not)
    site: dict = field(default_factory=dict)

    @classmethod
    def load(cls, path: str | None) -> BridgeState:
        if not path or not os.path.exists(path):
            return cls()
        try:
            with open(path, encoding="utf-8") as f:
                d = json.load(f)
            return cls(d.get("park_ha_axis_mas"), d.get("park_dec_axis_mas"), d.get("site", {}))
        except (OSError, ValueError) as e:
            log.warning("bridge state %s unreadable (%s): starting fresh", path, e)
            return cls()

    def save(self, path: str | None) -> None:
        if not path:
            return
        tmp = path + ".new"
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump({"park_ha_axis_mas": self.park_ha_axis_mas,
                       "park_dec_axis_mas": self.park_dec_axis_mas, "site": self.site}, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)           # atomic: a crash leaves the old file or the new one

    @property
    def has_park(self) -> bool:
        return self.park_ha_axis_mas is not None and self.park_dec_axis_mas is not None
