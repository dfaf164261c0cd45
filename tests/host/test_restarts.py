"""Nothing moves the mount unless a client asked: the board killed and restarted under the bridge,
in virtual time over the fault-injecting line (sim/vstack.py, sim/faulty_line.py).

What the host writes is sniffed on the wire (every command frame, FC23 or FC16 at the command
registers): after a restart - cold or warm, with a new boot id or the old one - no command that
moves the mount leaves the host until a client asks for motion again; the motion that was running
is reported once, to the client that asked for it.
"""

import random

import pytest
import regmap as R
from axis import codes as C
from valpaca import VAlpaca

from host.ascom_bridge.telescope import TelescopeDevice
from host.mount import errors as E
from sim.faulty_line import FaultMix
from sim.vstack import vstack

# the commands that move an axis (CMD_TRACKING only when it turns tracking on; a rate sent to a
# board that tracks by itself changes its motion too)
MOVES = {R.CMD_GOTO_RADEC, R.CMD_GOTO_HADEC, R.CMD_PULSE_GUIDE, R.CMD_PARK, R.CMD_CALIBRATE, R.CMD_GOTO_AXES,
         R.CMD_MOVE_AXIS, R.CMD_PULSE_AXIS, R.CMD_SEGMENT, R.CMD_OFFSET_AXES, R.CMD_TRACK_RATE}


def _regs(b: bytes) -> list[int]:
    return [b[i] << 8 | b[i + 1] for i in range(0, len(b) - 1, 2)]


def command_of(frame: bytes):
    """The (code, args) a request frame writes to the command registers, or None."""
    if len(frame) < 9:
        return None
    fc = frame[1]
    if fc == 0x17 and len(frame) >= 13:                       # write-read: the write is at offset 6
        addr, n = frame[6] << 8 | frame[7], frame[10]
        regs = _regs(frame[11:11 + n])
    elif fc == 0x10:
        addr, n = frame[2] << 8 | frame[3], frame[6]
        regs = _regs(frame[7:7 + n])
    else:
        return None
    if addr == R.HR_CMD_ID and len(regs) >= 2:
        return regs[1], regs[2:]
    if addr == R.HR_CMD and regs:
        return regs[0], regs[1:]
    return None


def moves_of(frames) -> list:
    out = []
    for f in frames:
        c = command_of(f)
        if c is not None and (c[0] in MOVES or (c[0] == R.CMD_TRACKING and c[1][:1] == [1])):
            out.append(c)
    return out


class Sniffer:
    """Every frame the host writes to the line, as written."""

    def __init__(self, line):
        self.frames = []
        real = line.write

        def write(data):
            self.frames.append(bytes(data))
            real(data)
        line.write = write


def _ready(vs, T, rng):
    """A calibrated, unparked, tracking mount (asked for by the client, as a user would)."""
    m = vs.mount
    s = m.refresh()
    if not (s.ra.calibrated and s.dec.calibrated):
        T.FindHome()
        assert vs.until(lambda: not T.Slewing, 300), "the calibration did not finish"
    if T.AtPark:
        T.Unpark()
    if not T.Tracking:
        T.Tracking = True
    vs.poll(0.3)


def _start(vs, T, act, rng):
    """Start one activity as client 7; True if it is a motion the client waits for."""
    lst = T.SiderealTime
    if act == "goto":
        T.SlewToCoordinatesAsync((lst + rng.uniform(-3, 3)) % 24, rng.uniform(-10, 70))
    elif act == "park":
        T.Park()
    elif act == "move":
        T.MoveAxis(rng.choice((0, 1)), rng.choice((-1, 1)) * rng.uniform(0.1, 1.0))
    elif act == "altaz":
        T.Tracking = False
        T.SlewToAltAzAsync(rng.uniform(100, 260), rng.uniform(25, 70))
    elif act == "guide":
        T.PulseGuide(rng.randint(0, 3), rng.randint(100, 1500))
    elif act == "home":
        T.FindHome()


def _asking_again(vs, ask) -> None:
    """What a user does when the faulty line fails a request: ask again, at most 5 times."""
    for attempt in range(5):
        try:
            ask()
            return
        except E.MountError as e:
            if "not answering" not in str(e) and "unreachable" not in str(e) or attempt == 4:
                raise
            vs.poll(1.0)


@pytest.mark.parametrize("seed", [36, 37, 38, 39])
def test_200_restarts_at_random_moments_move_nothing_until_a_client_asks(tmp_path, seed):
    """50 restarts a seed, four seeds (the 200 in parallel lanes)."""
    rng = random.Random(seed)
    vs = vstack(tmp_path, seed=seed, mix=FaultMix(), timeout_s=0.25)
    m = vs.mount
    T = VAlpaca(TelescopeDevice(m), client_id=7)
    other = VAlpaca(TelescopeDevice(m), client_id=8)       # a second client: only watches
    sniff = Sniffer(vs.line)
    tally = {"cold": 0, "warm": 0, "same id": 0, "interrupted": 0, "calibrated by the client": 0}
    for k in range(50):
        act = rng.choice(("goto", "goto", "park", "move", "altaz", "guide", "home"))
        _asking_again(vs, lambda: (_ready(vs, T, rng), _start(vs, T, act, rng)))
        vs.poll(rng.uniform(0.05, 4.0))
        running = m.motion.live_intent()
        owner = running.owner if running is not None else None
        cold, same_id = rng.random() < 0.35, rng.random() < 0.5
        old_id = vs.board.link.bank.boot_id
        n0 = len(sniff.frames)
        nb = vs.power_cycle(off_s=rng.uniform(1.1, 2.0))   # off longer than any frame sits on the line
        if same_id:                            # the one number repeats (a seeded simulator, a locked ROSC)
            nb.link.bank.boot_id = old_id
        if not cold:                           # the board came back calibrated, with time, maybe tracking
            nb.calibrate()
            nb.set_time(vs.clock.utc())
            if rng.random() < 0.5:
                nb.mount.set_tracking(True)
        tally["cold" if cold else "warm"] += 1
        tally["same id"] += same_id
        # nobody asks for motion: clients only watch, however long
        t_end = vs.clock.monotonic() + rng.uniform(2.0, 5.0)
        while vs.clock.monotonic() < t_end:
            vs.poll(0.5)
            try:
                other.Slewing, other.AtPark, other.RightAscension
            except E.MountError:
                pass                           # the line failed that poll: the client is told
        assert m.recovery.restarts == k + 1, f"restart {k} ({'cold' if cold else 'warm'}, same id {same_id}) unseen"
        assert moves_of(sniff.frames[n0:]) == [], (k, act, cold, moves_of(sniff.frames[n0:]))
        assert not m.state(max_age_s=5.0).slewing or nb.ra.mode in (C.MODE_SLEWING, C.MODE_STOPPING)
        # the interrupted motion is reported once, to its client; the other client never sees it
        if owner == "alpaca:7":
            with pytest.raises(E.DriverError, match="interrupted: the board restarted"):
                T.Slewing
            tally["interrupted"] += 1
        assert m.take_interrupted("alpaca:7") is None and m.take_interrupted("alpaca:8") is None
        if cold:
            # the client asks: the calibration's command leaves now, and only now
            n1 = len(sniff.frames)
            _asking_again(vs, lambda: _ready(vs, T, rng))
            assert any(c[0] == R.CMD_CALIBRATE for c in moves_of(sniff.frames[n1:]))
            tally["calibrated by the client"] += 1
    print(f"\n50 restarts: {tally}; {len(sniff.frames)} frames written, line faults {sum(vs.line.counts.values())}")
    assert tally["interrupted"] > 15 and tally["cold"] > 8 and tally["same id"] > 12
