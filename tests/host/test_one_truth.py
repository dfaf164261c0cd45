"""One truth about the mount: Alpaca, LX200, the console frame and EPICS report the same
state at the same instants, through a scripted night - a goto, MoveAxis, a flip, a park and unpark,
a calibration, a limit fault, a link loss - in virtual time (sim/vstack.py).

Each sample reads every face at one instant (nothing runs between the reads) and compares what each
says: slewing, tracking, parked, pier side, the position and, while the link is down, that every face
says so. The faces read the one published state (host/mount/state.py); none computes its own.
"""

import math

from valpaca import VAlpaca

from host.ascom_bridge.telescope import TelescopeDevice
from host.console.snapshot import snapshot
from host.lx200.session import Lx200Session, parse_dms, parse_hms
from host.mount import errors as E
from host.observatory.mount_epics import values as epics_values
from sim.faulty_line import FaultMix
from sim.vstack import vstack


class Faces:
    def __init__(self, vs):
        self.vs = vs
        m = vs.mount
        self.alpaca = VAlpaca(TelescopeDevice(m), client_id=3)
        self.watcher = VAlpaca(TelescopeDevice(m), client_id=4)   # reads only
        self.lx = Lx200Session(m)
        self.samples = []

    def _lx(self, cmd: str) -> str:
        return self.lx.feed(f":{cmd}#".encode()).decode("latin-1")

    def sample(self, label: str) -> dict:
        """Every face at this instant; asserts they agree and returns what they said."""
        m, w = self.vs.mount, self.watcher
        try:
            a = {"slewing": w.Slewing, "tracking": w.Tracking, "parked": w.AtPark, "side": w.SideOfPier,
                 "ra": w.RightAscension, "dec": w.Declination, "home": w.AtHome}
        except E.DriverError as e:
            a = {"down": str(e)}
        gu = self._lx("GU")
        lx = {"slewing": self._lx("D") == "|#", "tracking": self._lx("GW").startswith("PT"),
              "parked": "P" in gu, "home": "H" in gu, "side": {"E#": 0, "W#": 1}.get(self._lx("Gm"), -1),
              "ra": parse_hms(self._lx("GR")[:-1]), "dec": parse_dms(self._lx("GD")[:-1])}
        f = snapshot(m)
        con = {"slewing": f["slewing"], "tracking": f["tracking"], "parked": f["parked"], "home": f["at_home"],
               "side": {"east": 0, "west": 1}.get(f["pier_side"], -1), "ra": f["ra_h"], "dec": f["dec_deg"],
               "link": f["link"], "age_s": f["age_s"]}
        try:
            ep = {k: v for k, (v, _, _) in epics_values(m.state()).items()}
            ep = {"slewing": ep["SLEWING"] == "yes", "tracking": ep["TRACKING"] == "on",
                  "parked": ep["ATPARK"] == "yes", "home": ep["ATHOME"] == "yes",
                  "side": {"east": 0, "west": 1}.get(ep["PIERSIDE"], -1), "ra": ep["RA"], "dec": ep["DEC"]}
        except E.DriverError as e:
            ep = {"down": str(e)}
        out = {"label": label, "alpaca": a, "lx200": lx, "console": con, "epics": ep}
        self.samples.append(out)
        if "down" in a:
            # the link is down: every face says so (LX200 answers its failure replies)
            assert "down" in ep and "unreachable" in a["down"] and "unreachable" in ep["down"], out
            assert lx["ra"] is None and con["link"] == "down", out
            return out
        for face, got in (("lx200", lx), ("console", con), ("epics", ep)):
            for k in ("slewing", "tracking", "parked", "side"):
                assert got[k] == a[k], (label, face, k, got[k], a[k])
            for k in ("home",):
                assert got.get(k, a[k]) == a[k], (label, face, k)
            assert abs(((got["ra"] - a["ra"] + 12) % 24) - 12) * 15 * 3600 * math.cos(math.radians(a["dec"])) < 15.5, \
                (label, face, "ra", got["ra"], a["ra"])          # LX200 shows whole seconds of time
            assert abs(got["dec"] - a["dec"]) * 3600 < 1.01, (label, face, "dec", got["dec"], a["dec"])
        return out


def _until(vs, faces, cond, timeout_s, label, every_s=0.5):
    """Poll until cond(), sampling the faces every every_s (each sample must agree)."""
    t_end = vs.clock.monotonic() + timeout_s
    n = 0
    while not cond():
        assert vs.clock.monotonic() < t_end, f"{label}: not within {timeout_s} s"
        vs.poll(every_s)
        faces.sample(f"{label} {n}")
        n += 1
    return faces.sample(f"{label} done")


def test_every_face_reports_the_same_state_at_the_same_instants(tmp_path):
    vs = vstack(tmp_path, seed=21)
    faces = Faces(vs)
    T = faces.alpaca
    T.Tracking = True
    vs.poll(1.0)
    faces.sample("tracking")
    # a goto: slewing on every face while it runs, then landed
    T.SlewToCoordinatesAsync((T.SiderealTime - 2.0) % 24, 25.0)
    assert faces.sample("goto started")["alpaca"]["slewing"] is True
    _until(vs, faces, lambda: not T.Slewing, 300, "goto")
    # MoveAxis: slewing while it moves, also on LX200 and the console (they once ignored it)
    T.MoveAxis(0, 0.5)
    vs.poll(1.0)
    assert faces.sample("moveaxis")["lx200"]["slewing"] is True
    T.MoveAxis(0, 0.0)
    _until(vs, faces, lambda: not T.Slewing, 30, "moveaxis stop")
    # a flip to the other pier side
    side = T.SideOfPier
    T.SideOfPier = 1 - side
    _until(vs, faces, lambda: not T.Slewing, 400, "flip")
    assert faces.sample("flipped")["epics"]["side"] == 1 - side
    # park, unpark
    T.Park()
    _until(vs, faces, lambda: T.AtPark, 400, "park")
    T.Unpark()
    faces.sample("unparked")
    # a calibration a client asked for (FindHome): slewing everywhere while it runs
    T.FindHome()
    assert faces.sample("calibrating")["console"]["slewing"] is True
    _until(vs, faces, lambda: not T.Slewing, 300, "calibration")
    assert faces.sample("at home")["alpaca"]["home"] is True
    # a limit fault: the RA axis runs into its + limit switch during a MoveAxis
    T.Tracking = True
    vs.poll(1.0)
    T.MoveAxis(0, 1.0)
    vs.poll(1.0)
    vs.board.parts["ra"].switches.forced_pos = True
    _until(vs, faces, lambda: not T.Slewing, 30, "limit")
    s = vs.mount.state()
    assert any("limit" in f for f in s.faults), s.faults
    vs.board.parts["ra"].switches.forced_pos = False
    # a link loss: every face says the board is unreachable once the state is older than 2 s
    vs.line.mix = FaultMix(**{**vars(FaultMix.none()), "rep_drop": 1.0})
    vs.poll(3.0)
    assert "down" in faces.sample("link lost")["alpaca"]
    vs.line.mix = FaultMix.none()
    vs.poll(0.5)
    faces.sample("link back")
    labels = [x["label"] for x in faces.samples]
    print(f"\n{len(faces.samples)} samples agreed: {', '.join(labels[:6])}, ...")
    assert len(faces.samples) > 40
