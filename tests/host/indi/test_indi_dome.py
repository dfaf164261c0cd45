"""The dome domain as an INDI dome device (host/indi/dome.py), through INDI's own tools on the
simulated dome (sim/dome.py) beside the mount, at 20x real time: absolute position, shutter, park,
slaving to the telescope (DOME_AUTOSYNC), and the domain's refusals as Alert."""

import datetime as dt

from hostutil import alpaca_stack, fast_board, wait
from indi_tools import IndiTools, indi_mark

from host.dome.model import DomeModel
from host.indi.server import IndiServer
from sim.dome import SimDome

pytestmark = indi_mark("indi_getprop", "indi_setprop")
DOME = "skyaxis dome"
UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)


def test_the_dome_through_indis_tools(tmp_path):
    with alpaca_stack(tmp_path, speed=20, board=fast_board(seed=9), utc0=UTC0) as (b, srv, mount, server, T):
        dm = DomeModel(mount, SimDome())
        face = IndiServer(mount, port=0, dome=(DOME, dm)).start()
        t = IndiTools(face.port, tmp_path)
        try:
            props = t.all(f"{DOME}.*.*")
            for name in ("DOME_MOTION.DOME_CW", "DOME_ABORT_MOTION.ABORT", "ABS_DOME_POSITION.DOME_ABSOLUTE_POSITION",
                         "DOME_SHUTTER.SHUTTER_OPEN", "DOME_PARK.PARK", "DOME_AUTOSYNC.DOME_AUTOSYNC_ENABLE"):
                assert f"{DOME}.{name}" in props, name
            t.set(f"{DOME}.CONNECTION.CONNECT=On")
            assert wait(lambda: t.get(f"{DOME}.CONNECTION.CONNECT") == "On", 10, 0.2)
            t.set(f"{DOME}.ABS_DOME_POSITION.DOME_ABSOLUTE_POSITION=90")
            assert wait(lambda: t.get(f"{DOME}.ABS_DOME_POSITION._STATE") == "Busy", 5, 0.05)
            assert wait(lambda: t.get(f"{DOME}.ABS_DOME_POSITION._STATE") == "Ok", 30, 0.2)
            assert abs(t.number(f"{DOME}.ABS_DOME_POSITION.DOME_ABSOLUTE_POSITION") - 90) < 1.0
            assert abs(dm.azimuth_deg() - 90) < 1.0
            t.set(f"{DOME}.DOME_SHUTTER.SHUTTER_OPEN=On")
            assert wait(lambda: dm.d.shutter == 0 and t.get(f"{DOME}.DOME_SHUTTER._STATE") == "Ok", 60, 0.2)
            # slaving needs the telescope connected: refused with the domain's words, Alert
            t.set(f"{DOME}.DOME_AUTOSYNC.DOME_AUTOSYNC_ENABLE=On")
            assert wait(lambda: t.get(f"{DOME}.DOME_AUTOSYNC._STATE") == "Alert", 5, 0.1) and not dm.slaved
            T.Connected = True
            t.set(f"{DOME}.DOME_AUTOSYNC.DOME_AUTOSYNC_ENABLE=On")
            assert wait(lambda: dm.slaved and t.get(f"{DOME}.DOME_AUTOSYNC._STATE") == "Ok", 5, 0.1)
            t.set(f"{DOME}.ABS_DOME_POSITION.DOME_ABSOLUTE_POSITION=200")      # slaved: refused
            assert wait(lambda: t.get(f"{DOME}.ABS_DOME_POSITION._STATE") == "Alert", 5, 0.1)
            t.set(f"{DOME}.DOME_PARK.PARK=On")                                  # park ends the slaving
            assert wait(lambda: t.get(f"{DOME}.DOME_PARK.PARK") == "On" and
                        t.get(f"{DOME}.DOME_PARK._STATE") == "Ok", 60, 0.3)
            assert dm.at_park and not dm.slaved and abs(dm.azimuth_deg() - dm.park_deg) < 1.0
        finally:
            face.stop()
            dm.disconnect()
