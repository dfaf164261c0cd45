"""The INDI telescope's park position and options, PEC recording and learning, the pointing model
and the limits, in-process on the virtual mount (sim/vstack.py): each write is the domain's call,
each value the published state's, each refusal the domain's words and the vector Alert. The same
vectors over the wire with INDI's own tools: tests/host/indi/test_indi_telescope.py."""

import math

import pytest
from hostutil import fast_board

from host.indi.telescope import IndiTelescope
from host.mount import errors as E
from host.mount.limits import Limits
from sim.vstack import vstack


def _tel(tmp_path, **kw):
    vs = vstack(tmp_path, board=fast_board(seed=61), seed=61, **kw)
    tel = IndiTelescope(vs.mount)
    tel.refresh(vs.clock.monotonic())
    return vs, tel


def _refresh(vs, tel):
    vs.mount.poll_once()
    tel.refresh(vs.clock.monotonic())
    return tel.v


def test_the_park_position_is_shown_set_parked_at_and_refused_while_parked(tmp_path):
    vs, tel = _tel(tmp_path)
    m = vs.mount
    v = _refresh(vs, tel)
    pp = v["TELESCOPE_PARK_POSITION"]
    default = m.state().park_position
    assert default["default"] and pp.state == "Ok"
    assert pp.member("PARK_HA").value == pytest.approx(default["ha_h"], abs=1e-9)
    assert pp.member("PARK_DEC").value == pytest.approx(default["dec_deg"], abs=1e-9)
    # a new park position (HA -1.5 h, Dec +60): kept, shown, and where a park goes
    assert "HA -1.50000 h" in tel.handle("TELESCOPE_PARK_POSITION", {"PARK_HA": "-1:30:00", "PARK_DEC": "60"})
    v = _refresh(vs, tel)
    assert pp.member("PARK_HA").value == pytest.approx(-1.5, abs=1e-6)
    assert pp.member("PARK_DEC").value == pytest.approx(60.0, abs=1e-6)
    assert not m.state().park_position["default"]
    tel.handle("TELESCOPE_PARK", {"PARK": "On"})
    assert vs.until(lambda: m.state().at_park, 600), "never parked"
    pt = m.state().pointing
    ha_h = (math.degrees(pt.ha) + 180) % 360 / 15 - 12
    print(f"\nparked at HA {ha_h:+.6f} h, Dec {math.degrees(pt.dec):+.6f} deg (set -1.5 h, +60 deg)")
    assert abs(ha_h + 1.5) * 54000 * math.cos(math.radians(60)) < 1.0 and abs(math.degrees(pt.dec) - 60) * 3600 < 1.0
    # parked: changing it is refused with the domain's reason, the vector Alert
    with pytest.raises(E.InvalidOperation, match="parked: unpark"):
        tel.handle("TELESCOPE_PARK_POSITION", {"PARK_HA": "2", "PARK_DEC": "10"})
    v = _refresh(vs, tel)
    assert pp.state == "Alert" and pp.member("PARK_HA").value == pytest.approx(-1.5, abs=1e-6)
    tel.handle("TELESCOPE_PARK", {"UNPARK": "On"})
    assert vs.until(lambda: not m.state().at_park, 30)
    # outside the range INDI gives the numbers: the domain's words
    with pytest.raises(E.InvalidValue, match="park HA 13"):
        tel.handle("TELESCOPE_PARK_POSITION", {"PARK_HA": "13", "PARK_DEC": "10"})
    # PARK_DEFAULT: the board's own (mid-travel) again, as before
    assert "board's own" in tel.handle("TELESCOPE_PARK_OPTION", {"PARK_DEFAULT": "On"})
    v = _refresh(vs, tel)
    again = m.state().park_position
    assert again["default"] and again["ha_h"] == pytest.approx(default["ha_h"], abs=1e-9)
    assert pp.member("PARK_HA").value == pytest.approx(default["ha_h"], abs=1e-9)
    assert v["TELESCOPE_PARK_OPTION"].on() == [] and pp.state == "Alert"     # the 13 h refusal's, until
    tel.handle("TELESCOPE_PARK_POSITION", {"PARK_HA": str(default["ha_h"]), "PARK_DEC": str(default["dec_deg"])})
    assert _refresh(vs, tel)["TELESCOPE_PARK_POSITION"].state == "Ok"      # ... a write is accepted


def test_pec_recording_and_learning_through_the_skyaxis_pec_vector(tmp_path):
    vs, tel = _tel(tmp_path)
    m = vs.mount
    m.set_tracking(True)
    tel.handle("SKYAXIS_PEC", {"RECORD_START": "On"})
    vs.until(lambda: False, 3)                              # a few status reads recorded
    v = _refresh(vs, tel)
    st = v["SKYAXIS_PEC_STATUS"]
    assert m.state().pec["recording"] and st.member("RECORDING").value == "yes" and st.state == "Busy"
    assert int(st.member("SAMPLES").value) == m.state().pec["record_samples"] > 0
    assert v["SKYAXIS_PEC"].on() == ["RECORD_START"]
    # learning from three seconds of record: refused with the domain's reason, nothing plays
    with pytest.raises(E.InvalidOperation, match="cannot learn a periodic error"):
        tel.handle("SKYAXIS_PEC", {"LEARN": "On"})
    v = _refresh(vs, tel)
    assert v["SKYAXIS_PEC"].state == "Alert" and not m.state().pec["playing"]
    assert "recording stopped" in tel.handle("SKYAXIS_PEC", {"RECORD_STOP": "On"})
    v = _refresh(vs, tel)
    assert v["SKYAXIS_PEC_STATUS"].member("RECORDING").value == "no" and v["SKYAXIS_PEC"].state == "Idle"
    with pytest.raises(E.InvalidValue, match="one of"):
        tel.handle("SKYAXIS_PEC", {"RECORD_START": "On", "CLEAR": "On"})


def test_the_pointing_model_vectors_choose_terms_sync_mode_and_clear(tmp_path):
    vs, tel = _tel(tmp_path)
    m = vs.mount
    with pytest.raises(E.InvalidValue, match="XX"):
        tel.handle("SKYAXIS_POINTING_TERMS", {"TERMS": "IH,ID,XX"})
    v = _refresh(vs, tel)
    assert v["SKYAXIS_POINTING_TERMS"].state == "Alert" and "XX" not in m.state().pointing_model["requested_terms"]
    tel.handle("SKYAXIS_POINTING_TERMS", {"TERMS": "IH, ID,CH"})
    v = _refresh(vs, tel)
    assert m.state().pointing_model["requested_terms"] == ["IH", "ID", "CH"]
    assert v["SKYAXIS_POINTING_TERMS"].member("TERMS").value == "IH,ID,CH"
    assert v["SKYAXIS_POINTING_TERMS"].state == "Ok"
    tel.handle("SKYAXIS_SYNC_MODE", {"ZERO": "On"})
    v = _refresh(vs, tel)
    assert m.state().pointing_model["sync_mode"] == "zero" and v["SKYAXIS_SYNC_MODE"].on() == ["ZERO"]
    # each Sync in model mode is a point (the first also re-zeroes); the clear removes them
    tel.handle("SKYAXIS_SYNC_MODE", {"MODEL": "On"})
    p = m.pointing()
    m.sync_to_apparent(math.degrees(p.ra_app) / 15 % 24, math.degrees(p.dec_app))     # the first: re-zeroes
    p = m.pointing()
    m.sync_to_apparent((math.degrees(p.ra_app) / 15 + 10 / 54000) % 24, math.degrees(p.dec_app))
    v = _refresh(vs, tel)
    assert v["SKYAXIS_POINTING"].member("POINTS").value == str(m.state().pointing_model["points"]) == "2"
    assert "cleared" in tel.handle("SKYAXIS_POINTING_CLEAR", {"CLEAR": "On"})
    v = _refresh(vs, tel)
    assert v["SKYAXIS_POINTING"].member("POINTS").value == "0"


def test_the_limits_in_force_are_shown(tmp_path):
    lim = Limits(min_alt_deg=12.5, max_alt_deg=85.0, meridian_past_deg=7.5)
    vs, tel = _tel(tmp_path, limits=lim, min_altitude_deg=12.5)
    v = _refresh(vs, tel)
    lv = v["SKYAXIS_LIMITS"]
    got = {mm.name: mm.value for mm in lv.members}
    assert got == {"MIN_ALT": "12.5", "MAX_ALT": "85", "MERIDIAN_PAST": "7.5", "MERIDIAN_BEFORE": "none",
                   "HORIZON": "none", "LATCHED": ""}
    assert lv.state == "Ok" and lv.perm == "ro"
    with pytest.raises(E.InvalidOperation, match="cannot be written"):
        tel.handle("SKYAXIS_LIMITS", {"MIN_ALT": "0"})


def test_a_custom_park_position_survives_a_bridge_restart_and_a_new_calibration(tmp_path):
    """The park position is kept as axis angles in the bridge's state file: a bridge started
    again on it (the board calibrated anew meanwhile) shows it over INDI and parks there."""
    vs, tel = _tel(tmp_path)
    tel.handle("TELESCOPE_PARK_POSITION", {"PARK_HA": "2.25", "PARK_DEC": "30"})
    vs.mount.disconnect()
    vs2 = vstack(tmp_path, board=vs.board, seed=61)            # the same state file, a fresh bridge
    tel2 = IndiTelescope(vs2.mount)
    pp = _refresh(vs2, tel2)["TELESCOPE_PARK_POSITION"]
    assert pp.member("PARK_HA").value == pytest.approx(2.25, abs=1e-6)
    assert pp.member("PARK_DEC").value == pytest.approx(30.0, abs=1e-6)
    tel2.handle("TELESCOPE_PARK", {"PARK": "On"})
    assert vs2.until(lambda: vs2.mount.state().at_park, 600), "never parked"
    pt = vs2.mount.state().pointing
    ha_h = (math.degrees(pt.ha) + 180) % 360 / 15 - 12
    print(f"\nafter the restart: parked at HA {ha_h:+.6f} h, Dec {math.degrees(pt.dec):+.6f} deg (set 2.25 h, +30)")
    assert abs(ha_h - 2.25) * 54000 * math.cos(math.radians(30)) < 1.0
    assert abs(math.degrees(pt.dec) - 30) * 3600 < 1.0
