"""The bridge's periodic-error correction and backlash settings (docs/pec.md, docs/backlash.md).

Owns, for the RA axis, the recording of guide corrections (every RA PulseGuide
the bridge passes on, and the motor coordinate at every status poll), learning a
model from it (host/pec; a record taken while a model plays is a residual and
refines it), loading the model into the board and playing it, saving and
loading it (``--pec-model PATH``, reloaded after a board restart), and the
backlash of each axis (``--backlash-ra/--backlash-dec`` arcsec), sent at connect
and after a restart.  The Alpaca actions and the LX200 :$QZ commands call here.
"""

from __future__ import annotations

import logging
import os
from fractions import Fraction

from host.pec.learn import describe, learn
from host.pec.model import PecModel
from host.pec.parts import chain_parts
from host.pec.record import Recorder

log = logging.getLogger("skyaxis.pec")
AXES = ("ra", "dec")


class PecState:
    def __init__(self, mount, path: str | None = None, backlash_arcsec=(0.0, 0.0),
                 backlash_rate_arcsec_s: float = 150.0, parts: str = ""):
        self.m = mount
        self.path = path
        self.parts_spec = parts
        self.recorder = Recorder()
        self.model: PecModel | None = None
        self.play = False
        self.last_learned: dict | None = None
        for v in backlash_arcsec:
            if not 0 <= v <= 600:
                raise ValueError(f"backlash {v} arcsec out of range 0..600 arcsec")
        if not 1 <= backlash_rate_arcsec_s <= 36000:
            raise ValueError(f"backlash take-up rate {backlash_rate_arcsec_s} arcsec/s out of range 1..36000")
        self.backlash_arcsec = list(backlash_arcsec)
        self.backlash_rate_arcsec_s = backlash_rate_arcsec_s
        if path and os.path.exists(path):
            try:
                self.model = PecModel.load(path)
                self.play = bool(self.model.info.get("play", True))
            except (OSError, ValueError) as e:
                log.warning("PEC model %s unreadable (%s): starting without one", path, e)

    # ---- hooks from the mount ----

    def on_status(self, t_s: float, s) -> None:
        if self.recorder.active and s.ra.mode_name == "tracking":
            self.recorder.sample(t_s, s.ra.motor)

    def on_pulse(self, t_s: float, direction: int, duration_ms: int) -> None:
        """An RA pulse went to the board: W (3) moves +X, E (2) -X, at the RA guide rate."""
        if direction in (2, 3) and self.recorder.active:
            rate = self._guide_rate_hz()
            self.recorder.pulse(t_s, rate if direction == 3 else -rate, duration_ms / 1000)

    def apply(self) -> None:
        """Send backlash and the model (connect, after a restart)."""
        for i in range(2):
            self._send_backlash(i)
        if self.model is not None:
            try:
                self._load_model(self.model, self.play)
            except ValueError as e:
                log.error("PEC model not loaded: %s", e)

    # ---- helpers ----

    def _ppr(self, axis: int = 0) -> Fraction:
        s = self.m.fresh()
        return (s.ra if axis == 0 else s.dec).ppr

    def _guide_rate_hz(self) -> float:
        return self.m.guiding.rate_ra_deg_s * float(self._ppr(0)) / 360.0

    def _parts(self):
        return chain_parts(self.m.cfg[0].profile, self.parts_spec)

    def _send_backlash(self, axis: int) -> None:
        ppr = float(self._ppr(axis))
        pulses = int(round(self.backlash_arcsec[axis] * ppr / 1296000))
        rate = max(1, min(65535, int(round(self.backlash_rate_arcsec_s * ppr / 1296000))))
        self.m.command(self.m.board().set_backlash, axis, pulses, rate)

    def _load_model(self, model: PecModel, play: bool) -> None:
        model.check_board(self._ppr(0), "ra")
        model.load_into(self.m.board(), 0, play)

    # ---- commands (actions, LX200, tools) ----

    def record(self, on: bool) -> dict:
        if on:
            s = self.m.fresh()
            if not s.ra.tracking:
                from host.mount import errors as E
                raise E.InvalidOperation("PEC recording needs the mount tracking and guided: start tracking first")
            self.recorder.start()
            p = self.m.cfg[0].profile
            self.recorder.meta = {"axis": "ra", "ppr": str(s.ra.ppr), "worm_ratio": p["worm_ratio"],
                                  "gearbox_ratio": p["gearbox_ratio"], "track_hz": self.m.cfg[0].track_hz,
                                  "time": "UTC seconds since 1970"}
        else:
            self.recorder.stop()
        return self.report()

    def save_record(self, path: str) -> dict:
        from host.mount import errors as E
        try:
            self.recorder.save(path)
        except OSError as e:
            raise E.InvalidValue(f"cannot write the PEC record to {path!r}: {e}") from None
        return self.report()

    def learn(self) -> dict:
        """Learn from the record (a residual if a model plays), load and play it, save it."""
        from host.mount import errors as E
        self.recorder.stop()
        t, mm, y = self.recorder.series()
        ppr = self._ppr(0)
        try:
            got = learn(t, mm, y, self._parts(), ppr)
        except ValueError as e:
            raise E.InvalidOperation(f"cannot learn a periodic error: {e}") from None
        track_hz = float(self.m.cfg[0].track_hz) or 1.0
        new = PecModel.from_learned("ra", ppr, track_hz, got, source="bridge guide pulses")
        playing = self.model is not None and self.play and self.m.fresh().ra.pec_playing
        model = self.model.refined(new) if playing else new
        model.info["play"] = True
        try:
            self._load_model(model, True)
        except ValueError as e:
            raise E.InvalidValue(str(e)) from None
        self.model, self.play = model, True
        self.last_learned = {"residual_of_playing_model": playing, "warnings": got.warnings,
                             "rms_in_arcsec": got.rms_in_pulses * model.arcsec_per_pulse,
                             "rms_out_arcsec": got.rms_out_pulses * model.arcsec_per_pulse,
                             "samples": got.samples, "rejected": got.rejected}
        if self.path:
            model.save(self.path)
        return self.report()

    def play_or_learn(self) -> dict:
        """LX200 :$QZ+ (OnStep): learn from the record first if one runs, then play."""
        return self.learn() if self.recorder.active else self.set_play(True)

    def set_play(self, on: bool) -> dict:
        from host.mount import errors as E
        if on and self.model is None:
            raise E.InvalidOperation("no PEC model to play: record while guiding, then learn (or load a model)")
        if self.model is not None:
            self.model.info["play"] = on
            self._load_model(self.model, on)
        self.play = on
        return self.report()

    def clear(self) -> dict:
        self.m.command(self.m.board().pec_clear, 0)
        self.model, self.play = None, False
        self.recorder.stop()
        if self.path and os.path.exists(self.path):
            os.replace(self.path, self.path + ".cleared")
        return self.report()

    def save(self, path: str) -> dict:
        from host.mount import errors as E
        if self.model is None:
            raise E.InvalidOperation("no PEC model to save")
        try:
            self.model.save(path or self.path)
        except (OSError, TypeError) as e:
            raise E.InvalidValue(f"cannot save the PEC model to {path!r}: {e}") from None
        return self.report()

    def load(self, path: str) -> dict:
        from host.mount import errors as E
        try:
            model = PecModel.load(path)
            self._load_model(model, True)
        except (OSError, ValueError) as e:
            raise E.InvalidValue(f"cannot load the PEC model {path!r}: {e}") from None
        self.model, self.play = model, True
        return self.report()

    def set_backlash(self, axis: int, arcsec: float, rate_arcsec_s: float | None = None) -> dict:
        from host.mount import errors as E
        if not 0 <= arcsec <= 600:
            raise E.InvalidValue(f"backlash {arcsec} arcsec out of range 0..600 arcsec")
        if rate_arcsec_s is not None:
            if not 1 <= rate_arcsec_s <= 36000:
                raise E.InvalidValue(f"take-up rate {rate_arcsec_s} arcsec/s out of range 1..36000 arcsec/s")
            self.backlash_rate_arcsec_s = rate_arcsec_s
        self.backlash_arcsec[axis] = arcsec
        self._send_backlash(axis)
        return self.report()

    def summary(self, s) -> dict:
        """What the published state carries (no board read): the record, the model, playback."""
        rec = self.recorder
        span = rec.samples[-1][0] - rec.samples[0][0] if rec.samples else 0.0
        ll = self.last_learned or {}
        return {"recording": rec.active, "record_samples": len(rec.samples), "record_span_s": span,
                "playing": s.ra.pec_playing, "model": self.model is not None,
                "components": len(self.model.components) if self.model is not None else 0,
                "learned_rms_in_arcsec": ll.get("rms_in_arcsec"), "learned_rms_out_arcsec": ll.get("rms_out_arcsec")}

    def report(self) -> dict:
        s = self.m.fresh()
        out = {"recording": self.recorder.active, "record_samples": len(self.recorder.samples),
               "record_pulses": len(self.recorder.pulses),
               "playing": s.ra.pec_playing, "applied": s.ra.pec_applied,
               "backlash_arcsec": {"ra": self.backlash_arcsec[0], "dec": self.backlash_arcsec[1]},
               "backlash_rate_arcsec_s": self.backlash_rate_arcsec_s, "model": None,
               "last_learned": self.last_learned}
        if self.recorder.samples:
            out["record_span_s"] = self.recorder.samples[-1][0] - self.recorder.samples[0][0]
        if self.model is not None:
            mdl = self.model
            parts = self._parts()
            span = float(mdl.info.get("span_pulses", 0) or 0) or 1e9
            out["model"] = {"axis": mdl.axis, "info": mdl.info,
                            "components": [describe(x, parts, mdl.ppr, mdl.track_hz, mdl.arcsec_per_pulse, span)
                                           for x in mdl.components]}
        return out
