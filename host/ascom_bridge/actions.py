"""The skyaxis:* Alpaca actions (Action / SupportedActions): the bridge's own functions beyond ITelescopeV4.

The clock offset, the status, the pointing model and its points, the PEC record/model and the
backlash, the limits, the link's health, a moving object's ephemeris, the field rotation and the
explicit re-zeroing Sync (docs/alpaca.md lists them with their arguments and answers).  A mixin of
TelescopeDevice: ``self.m`` is the mount model; answers are strict JSON.
"""

from __future__ import annotations

import json
import math
import re

from host.mount import errors as E
from host.mount.errors import check_value
from host.units import SIDEREAL_RAD_S

_NUM = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")      # a plain decimal number

ACTIONS = ["skyaxis:timeoffset", "skyaxis:status", "skyaxis:pointing", "skyaxis:pointing.terms",
           "skyaxis:pointing.clear", "skyaxis:pointing.remove", "skyaxis:pointing.syncmode", "skyaxis:pointing.import",
           "skyaxis:pointing.plot", "skyaxis:ephemeris", "skyaxis:fieldrotation",
           "skyaxis:pec", "skyaxis:pec.record", "skyaxis:pec.learn", "skyaxis:pec.play", "skyaxis:pec.clear",
           "skyaxis:pec.save", "skyaxis:pec.load", "skyaxis:pec.plot", "skyaxis:backlash", "skyaxis:limits",
           "skyaxis:link", "skyaxis:sync.rezero", "skyaxis:offset.pulses", "skyaxis:offset.sky", "skyaxis:clear",
           "skyaxis:padrate"]


def _json(obj) -> str:
    """An action's answer as strict JSON: an undefined number (the sigma of a one-point fit) is
    null, not Python's NaN, which JSON.parse and most clients refuse."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v
    return json.dumps(clean(obj), allow_nan=False)


class SkyaxisActions:
    """Action and SupportedActions of the Alpaca telescope (self.m: the mount model)."""

    def get_supportedactions(self, p):
        return ACTIONS

    def put_action(self, p):
        a = p.raw("Action").lower()
        owner = "alpaca:" + p.opt("ClientID", "?")
        if a == "skyaxis:timeoffset":
            st = self.m.state()
            return {"offset_ms": st.time_offset_ms, "uncertainty_ms": st.time_uncertainty_ms}
        if a == "skyaxis:link":
            return self.m.link_health()
        if a == "skyaxis:clear":
            # the emergency stop (once its loop is closed) and the latched faults (docs/safety.md)
            self.m.clear_fault()
            st = self.m.state()
            return _json({"estop": st.status.estop, "estop_open": st.status.estop_open, "needs": st.needs,
                          "faults": list(st.faults)})
        if a == "skyaxis:padrate":
            # the hand pad's rate (docs/wiring.md): guide, centre or slew; no parameter: the rate now
            arg = p.opt("Parameters").strip()
            if arg:
                self.m.set_pad_rate(arg)
            st = self.m.state()
            return _json({"rate": st.pad_rate, "moving": st.pad_moving, "st4_guiding": st.st4_guiding,
                          "last_refusal": st.inputs_note})
        if a == "skyaxis:sync.rezero":
            # a deliberate re-zero on a star however far it is from the model's idea: "RA_h Dec_deg"
            args = p.opt("Parameters").split()
            if len(args) != 2 or not all(_NUM.match(x) for x in args):
                raise E.InvalidValue("skyaxis:sync.rezero takes 'RA_hours Dec_degrees' (apparent place of date)")
            ra = check_value("RightAscension", float(args[0]), 0, 24, "hours", hi_open=True)
            dec = check_value("Declination", float(args[1]), -90, 90, "degrees")
            self.m.sync_to_apparent(ra, dec, rezero=True)
            self.target_ra, self.target_dec = ra, dec
            return _json(self.m.call(self.m.pstate.report))
        if a in ("skyaxis:offset.pulses", "skyaxis:offset.sky"):
            # seed 000 P0-5 / P0-7 / §5.4: move by pulses ("dX_ra dX_dec") or by a sky offset
            # ("dRA_arcsec dDec_arcsec", RA in arcseconds of RA), tracking kept, 0 = that axis clamped
            args = p.opt("Parameters").split()
            if a == "skyaxis:offset.pulses":
                if len(args) != 2 or not all(re.fullmatch(r"[+-]?[0-9]+", x) for x in args):
                    raise E.InvalidValue("skyaxis:offset.pulses takes 'dX_ra dX_dec' (whole pulses, machine sense)")
                return self.m.offset_pulses(int(args[0]), int(args[1]), owner=owner)
            if len(args) != 2 or not all(_NUM.match(x) for x in args):
                raise E.InvalidValue("skyaxis:offset.sky takes 'dRA_arcsec dDec_arcsec' (RA in arcseconds of RA)")
            return self.m.offset_sky(float(args[0]), float(args[1]), owner=owner)
        if a == "skyaxis:status":
            s = self.m.state().status
            return {"ra_mode": s.ra.mode_name, "ra_reason": s.ra.reason_name,
                    "dec_mode": s.dec.mode_name, "dec_reason": s.dec.reason_name,
                    "ra_x": s.ra.x, "dec_x": s.dec.x,                 # machine coordinates, pulses
                    "ra_ppr": float(s.ra.ppr), "dec_ppr": float(s.dec.ppr)}   # pulses per axis turn (K_x)
        if a.startswith("skyaxis:pointing"):
            return self._pointing_action(a, p.opt("Parameters").strip())
        if a == "skyaxis:limits":
            return _json(self.m.limit_report())
        if a.startswith("skyaxis:pec") or a == "skyaxis:backlash":
            return self._pec_action(a, p.opt("Parameters").strip())
        if a == "skyaxis:fieldrotation":
            pt = self.m.state().pointing
            q0 = self.m.astro.parallactic_angle(pt.ha, pt.dec)
            q1 = self.m.astro.parallactic_angle(pt.ha + SIDEREAL_RAD_S, pt.dec)   # one second on
            rate = math.degrees(((q1 - q0 + math.pi) % (2 * math.pi)) - math.pi)
            return _json({"parallactic_angle_deg": math.degrees(q0), "rate_deg_s": rate,
                               "field_rotates": self.m.altaz})
        if a == "skyaxis:ephemeris":
            path = p.opt("Parameters").strip()
            if not path:
                self.m.stop_ephemeris()
                return _json({"following": None})
            try:
                return _json(self.m.follow_ephemeris(path, owner=owner))
            except (OSError, ValueError) as e:
                raise E.InvalidValue(f"ephemeris {path!r}: {e}") from None
        raise E.MountError(f"action {a!r} not supported: {', '.join(ACTIONS)}")

    def _pointing_action(self, a, arg):
        """The pointing model (docs/pointing.md): report, choose terms, clear, sync mode, import, plot
        (one domain operation: host/mount/model.py's call)."""
        return self.m.call(self._pointing_op, a, arg)

    def _pointing_op(self, a, arg):
        ps = self.m.pstate
        if a == "skyaxis:pointing.terms":
            ps.set_terms_checked(arg.replace(",", " ").split() or ps.model.requested)
        elif a == "skyaxis:pointing.clear":
            ps.clear()
        elif a == "skyaxis:pointing.remove":
            if not re.fullmatch(r"[0-9]+", arg):
                raise E.InvalidValue(f"skyaxis:pointing.remove needs a point's index (0, 1, ...), got {arg!r}")
            try:
                ps.remove(int(arg))
            except ValueError as e:
                raise E.InvalidValue(str(e)) from None
        elif a == "skyaxis:pointing.syncmode":
            ps.set_sync_mode(arg)
        elif a == "skyaxis:pointing.import":
            try:
                ps.import_points(arg)
            except (OSError, ValueError) as e:
                raise E.InvalidValue(f"cannot import points from {arg!r}: {e}") from None
        elif a == "skyaxis:pointing.plot":
            if not ps.model.fit_result:
                raise E.InvalidOperation("no pointing model to plot: Sync on some stars first")
            from host.pointing.plot import plot_residuals
            try:
                plot_residuals(ps.model, ps.points, arg)
            except OSError as e:
                raise E.InvalidValue(f"cannot write the plot to {arg!r}: {e}") from None
        elif a != "skyaxis:pointing":
            raise E.MountError(f"action {a!r} not supported: {', '.join(ACTIONS)}")
        return _json(ps.report())

    def _pec_action(self, a, arg):
        """Periodic-error correction and backlash (docs/pec.md): report, record start|stop, learn,
        play on|off, clear, save/load PATH, plot PATH; backlash 'ra|dec ARCSEC [RATE_ARCSEC_S]'."""
        return self.m.call(self._pec_op, a, arg)

    def _pec_op(self, a, arg):
        pec = self.m.pec
        if a == "skyaxis:pec":
            r = pec.report()
        elif a == "skyaxis:pec.record":
            if arg.startswith("save "):
                r = pec.save_record(arg[5:].strip())
            elif arg in ("", "start", "stop"):
                r = pec.record(arg != "stop")
            else:
                raise E.InvalidValue(f"PEC record {arg!r}: 'start' (default), 'stop' or 'save PATH'")
        elif a == "skyaxis:pec.learn":
            r = pec.learn()
        elif a == "skyaxis:pec.play":
            if arg not in ("on", "off"):
                raise E.InvalidValue(f"PEC play {arg!r}: 'on' or 'off'")
            r = pec.set_play(arg == "on")
        elif a == "skyaxis:pec.clear":
            r = pec.clear()
        elif a == "skyaxis:pec.save":
            r = pec.save(arg)
        elif a == "skyaxis:pec.load":
            if not arg:
                raise E.InvalidValue("PEC load needs the model file's path as Parameters")
            r = pec.load(arg)
        elif a == "skyaxis:pec.plot":
            if not arg:
                raise E.InvalidValue("PEC plot needs a PNG path as Parameters")
            from host.pec.plot import plot_record
            t, mm, y = pec.recorder.series()
            if len(t) < 2 or pec.model is None:
                raise E.InvalidOperation("nothing to plot: record while guiding and learn first")
            try:
                plot_record(t, mm, y, pec.model, arg)
            except OSError as e:
                raise E.InvalidValue(f"cannot write the plot to {arg!r}: {e}") from None
            r = pec.report()
        elif a == "skyaxis:backlash":
            parts = arg.replace(",", " ").split()
            try:
                axis = ("ra", "dec").index(parts[0].lower())
                val = float(parts[1])
                rate = float(parts[2]) if len(parts) > 2 else None
            except (IndexError, ValueError):
                raise E.InvalidValue(f"backlash {arg!r}: 'ra|dec ARCSEC [TAKE_UP_ARCSEC_S]'") from None
            r = pec.set_backlash(axis, val, rate)
        else:
            raise E.MountError(f"action {a!r} not supported: {', '.join(ACTIONS)}")
        return _json(r)
