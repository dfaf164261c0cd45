"""Guide corrections as PEC learning samples: what the bridge sent and what the board reported.

Owns ``Recorder``: while recording, every RA guide pulse the bridge sends is kept
as (start s, signed rate pulses/s, duration s), and every status poll adds a sample
(t s, motor coordinate M).  The correction the guider needed up to time t is the
integral of the pulses, G(t) (each pulse ramps the target over its duration, as the
firmware's guide engine does); with the star offset r still measured (a guider that
reports it), y = G - r K.  A bridge sees only the pulses, so its samples carry the
guider's lag (docs/pec.md: a second pass while the first model plays removes most of
it).  CSV save/load keeps a record for ``python -m host.tools pec``.
"""

from __future__ import annotations

import bisect
import csv
import json
import threading
from dataclasses import dataclass, field


def cumulative_pulses(pulses: list, t: float) -> float:
    """G(t): pulses moved by every guide pulse (start, rate, duration) up to time t."""
    g = 0.0
    for t0, rate, dur in pulses:
        if t <= t0:
            break
        g += rate * min(dur, t - t0)
    return g


@dataclass
class Recorder:
    samples: list = field(default_factory=list)     # (t_s, motor)
    pulses: list = field(default_factory=list)      # (t_start_s, rate_pulses_s, duration_s)
    active: bool = False
    meta: dict = field(default_factory=dict)        # the axis's ppr, gear ratios, tracking rate

    def __post_init__(self):
        self._lock = threading.Lock()

    def start(self) -> None:
        with self._lock:
            self.samples.clear()
            self.pulses.clear()
            self.active = True

    def stop(self) -> None:
        self.active = False

    def sample(self, t_s: float, motor: int) -> None:
        if self.active:
            with self._lock:
                if not self.samples or t_s > self.samples[-1][0]:
                    self.samples.append((t_s, motor))

    def pulse(self, t_s: float, rate_pulses_s: float, duration_s: float) -> None:
        if self.active:
            with self._lock:
                i = bisect.bisect(self.pulses, (t_s,))
                self.pulses.insert(i, (t_s, rate_pulses_s, duration_s))

    def series(self) -> tuple[list, list, list]:
        """(t, M, y = G) for learn(): the corrections the guider sent, at every sample."""
        with self._lock:
            s = list(self.samples)
            p = list(self.pulses)
        t = [a for a, _ in s]
        return t, [b for _, b in s], [cumulative_pulses(p, a) for a in t]

    def save(self, path: str) -> None:
        with self._lock, open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["kind", "t_s", "value", "duration_s"])
            if self.meta:
                w.writerow(["meta", "", json.dumps(self.meta), ""])
            for t, mm in self.samples:
                w.writerow(["sample", f"{t:.4f}", mm, ""])
            for t, r, d in self.pulses:
                w.writerow(["pulse", f"{t:.4f}", f"{r:.6f}", f"{d:.4f}"])

    @classmethod
    def load(cls, path: str) -> Recorder:
        rec = cls()
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        if not rows or rows[0][:2] != ["kind", "t_s"]:
            raise ValueError(f"{path}: not a skyaxis PEC record (header kind,t_s,value,duration_s)")
        for n, row in enumerate(rows[1:], start=2):
            try:
                if row[0] == "meta":
                    rec.meta = json.loads(row[2])
                elif row[0] == "sample":
                    rec.samples.append((float(row[1]), int(row[2])))
                elif row[0] == "pulse":
                    rec.pulses.append((float(row[1]), float(row[2]), float(row[3])))
                else:
                    raise ValueError(row[0])
            except (ValueError, IndexError, json.JSONDecodeError):
                raise ValueError(f"{path}:{n}: bad row {row!r}") from None
        rec.pulses.sort()
        return rec
