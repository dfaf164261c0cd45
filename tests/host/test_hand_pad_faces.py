"""The hand pad and the ST-4 port through the bridge, in virtual time: what the pad does
is visible to every face (Slewing while it moves, the position follows), its rate is set from every
face and kept across a board restart, and the ST-4 port is off on an alt-az mount."""

import json

import pytest
import regmap as R
from valpaca import VAlpaca

from host.ascom_bridge.telescope import TelescopeDevice
from host.console.snapshot import snapshot
from host.lx200.session import Lx200Session
from host.mount import errors as E
from host.observatory.mount_epics import values as epics_values
from sim.board import Board, altaz_axes
from sim.vstack import vstack

PAD_W, ST4_N = 4, 2                                  # input bit numbers (regmap.INP_*)


def test_the_pads_move_is_slewing_on_every_face_and_the_position_follows(tmp_path):
    vs = vstack(tmp_path, seed=39)
    m, b = vs.mount, vs.board
    T = VAlpaca(TelescopeDevice(m), client_id=4)
    T.Tracking = True
    vs.poll(1.0)
    r = json.loads(T.Action("skyaxis:padrate", "slew"))
    assert r["rate"] == "slew" and b.mount.operator.pad_rate == R.PAD_RATE_SLEW
    assert not T.Slewing
    ha0 = T.SiderealTime - T.RightAscension
    b.operator_io.press(PAD_W)                       # west: the hour angle grows
    vs.poll(2.0)
    st = m.state()
    assert T.Slewing and st.pad_moving and "hand pad" in st.moving
    assert epics_values(st)["SLEWING"][0] == "yes" and epics_values(st)["PAD"][0] == "slew, moving"
    assert snapshot(m)["hand_pad"]["moving"] and Lx200Session(m).feed(b":D#") == b"|#"
    b.operator_io.release(PAD_W)
    assert vs.until(lambda: not T.Slewing, 30)
    st = m.state()
    assert st.tracking and not st.pad_moving and st.intent is None    # tracks on; nothing to resume
    dha_deg = ((T.SiderealTime - T.RightAscension - ha0 + 12) % 24 - 12) * 15
    print(f"\nhand pad W at slew rate for 2 s: the bridge's hour angle moved {dha_deg:+.3f} deg")
    assert 1.0 < dha_deg < 3.0                       # ~2 s at 1 deg/s, with the ramps
    # the rate from every face: LX200's rate keys, EPICS's PADRATE (through the domain), a bad one refused
    lx = Lx200Session(m)
    assert lx.feed(b":RG#") == b"" and m.state().pad_rate == "guide"
    assert lx.feed(b":RC#") == b"" and m.state().pad_rate == "centre"
    m.set_pad_rate(2)
    assert m.state().pad_rate == "slew" and b.mount.operator.pad_rate == R.PAD_RATE_SLEW
    with pytest.raises(E.InvalidValue, match="hand-pad rate"):
        T.Action("skyaxis:padrate", "warp")
    # the pad's own rate key: the board's rate, which the bridge reports and keeps
    b.operator_io.press(8, 100_000)
    vs.poll(0.5)
    assert m.state().pad_rate == "guide"
    # a press the board refuses is reported with its reason
    T.Park()
    assert vs.until(lambda: not T.Slewing, 300) and T.AtPark
    b.operator_io.press(PAD_W, 500_000)
    vs.poll(1.0)
    assert "hand pad W refused: parked" in m.state().inputs_note
    assert json.loads(T.Action("skyaxis:padrate", ""))["last_refusal"] == m.state().inputs_note


def test_a_board_restart_keeps_the_pads_rate(tmp_path):
    vs = vstack(tmp_path, seed=40)
    m = vs.mount
    T = VAlpaca(TelescopeDevice(m), client_id=5)
    T.Action("skyaxis:padrate", "guide")
    vs.power_cycle()
    assert vs.until(lambda: m.recovery.restarts == 1 and m.recovery.step is None, 30)
    vs.poll(0.5)
    assert vs.board.mount.operator.pad_rate == R.PAD_RATE_GUIDE and m.state().pad_rate == "guide"


def test_the_st4_port_is_off_on_an_altaz_mount(tmp_path):
    az, alt = altaz_axes()
    vs = vstack(tmp_path, board=Board(az, alt, link=True, seed=41), mount_type="altaz", track_correction="full")
    b = vs.board
    vs.poll(0.5)
    op = b.mount.operator
    assert not op.st4_on and op.pad_on
    b.operator_io.press(ST4_N, 500_000)
    vs.poll(1.0)
    assert op.refused == 1 and "ST-4 Dec+ refused: input switched off" in vs.mount.state().inputs_note
