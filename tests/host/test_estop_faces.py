"""The emergency stop through the bridge, in virtual time: every face reports it, every
motion is refused with its reason, a clear needs the loop closed, and the axes must be calibrated
again after the drives were off - which the bridge does not mistake for a board restart."""

import json

import pytest
from valpaca import VAlpaca

from host.ascom_bridge.telescope import TelescopeDevice
from host.console.snapshot import snapshot
from host.lx200.session import Lx200Session
from host.mount import errors as E
from host.observatory.mount_epics import values as epics_values
from sim.vstack import vstack


def test_an_emergency_stop_is_reported_everywhere_and_cleared_only_with_its_loop_closed(tmp_path):
    vs = vstack(tmp_path, seed=38)
    m, b = vs.mount, vs.board
    T = VAlpaca(TelescopeDevice(m), client_id=3)
    lx = Lx200Session(m)
    T.Tracking = True
    vs.poll(1.0)
    T.SlewToCoordinatesAsync((T.SiderealTime + 3.0) % 24, 20.0)
    vs.poll(2.0)
    assert T.Slewing
    b.safety.opened = True                           # the red button
    assert vs.until(lambda: not T.Slewing, 30), "the axes did not brake to rest"
    st = m.state()
    assert st.status.estop and st.status.estop_open and not st.status.ra.drive_on
    assert any("EMERGENCY STOP" in f for f in st.faults) and "EMERGENCY STOP" in st.needs
    assert any("EMERGENCY STOP" in f for f in snapshot(m)["faults"])
    ep = epics_values(st)
    assert "EMERGENCY STOP" in ep["FAULTS"][0] and "EMERGENCY STOP" in ep["NEEDS"][0]
    # every motion is refused with the reason, on every face
    for attempt in (lambda: T.SlewToCoordinatesAsync(3.0, 20.0), lambda: T.PulseGuide(0, 500),
                    lambda: T.MoveAxis(0, 0.5), lambda: T.Park(), lambda: T.FindHome()):
        with pytest.raises(E.MountError, match="EMERGENCY STOP|emergency stop"):
            attempt()
    assert lx.feed(b":Sr03:00:00#:Sd+20*00:00#") == b"11" and lx.feed(b":MS#").startswith(b"2")
    assert b.ra.mode != 3 and b.dec.mode != 3                            # nothing slews
    # a clear with the loop still open clears nothing
    with pytest.raises(E.MountError, match="emergency stop"):
        T.Action("skyaxis:clear", "")
    assert m.state().status.estop
    # closed and cleared: the drives on again, the axes to be calibrated (FindHome), no "restart"
    b.safety.opened = False
    vs.poll(0.5)
    r = json.loads(T.Action("skyaxis:clear", ""))
    assert r["estop"] is False and "FindHome" in r["needs"]
    vs.poll(1.0)
    st = m.state()
    assert st.status.ra.drive_on and st.status.dec.drive_on and not st.calibrated
    assert m.recovery.restarts == 0
    T.FindHome()
    assert vs.until(lambda: not T.Slewing, 300)
    assert m.state().calibrated and m.state().needs is None
