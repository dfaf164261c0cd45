"""Periodic-error correction in the firmware: phase from the machine count, exact rate
modulation, X unaffected, play/hold/clear, refusals, index sensor (both lanes)."""

from axis import codes as C
from axis.pec import MAX_HZ
from fw_fakes import FakeHal, step, tracking_mount

# the MTM-500 motor: C*k/j = 112000*46/2021 pulses per motor revolution
MOTOR_PN = 5152000
MOTOR_PD = 2021


def test_correction_rides_in_the_pulse_train_and_x_stays_on_the_sky():
    m, clock, hals = tracking_mount()
    ra = m.ra
    # 5 pulses (0.75") at the motor period, in 1/256 pulse
    assert ra.pec_term(0, MOTOR_PN, MOTOR_PD, 5 * 256, -3 * 256, 0) == C.OK
    assert ra.pec_config(8, 1) == C.OK
    step(m, clock, hals, 100)                 # catch-up from 0 at <= MAX_HZ
    worst_follow = 0
    worst_train = 0
    peak = 0
    for _ in range(3000):                     # 30 s: > 1 motor period (25.5 s)
        step(m, clock, hals, 1)
        p = ra.pec.nco.count
        c = ra.pec.value >> 8                 # the correction the model asks for, whole pulses
        worst_follow = max(worst_follow, abs(p - c))
        # what actually left the pin, minus the object counter: the correction
        emitted = hals[0].count() + ra.x_offset + ra.x_bias - ra.obj.count
        worst_train = max(worst_train, abs(emitted - p))
        peak = max(peak, abs(p))
        assert -1 <= ra.xd <= 1               # the pointing loop never sees it
        assert ra.mode == C.MODE_TRACKING and ra.pec.applied
    assert worst_follow <= 1
    assert worst_train <= 2
    assert peak >= 5                          # sqrt(5^2 + 3^2) = 5.8 pulses of swing


def test_phase_comes_from_the_motor_coordinate_not_from_power_on():
    """Two boards whose counters started at different places but are calibrated to the same
    motor coordinate compute the same correction."""
    vals = []
    for start in (0, 12345):
        m, clock, hals = tracking_mount()
        ra = m.ra
        hals[0].nco.count += start            # the counter began elsewhere at power-on
        ra.count_prev += start
        ra.x_offset -= start                  # ... and calibration found the same M
        ra.pec_term(3, MOTOR_PN, MOTOR_PD, 0, 8 * 256, 0)
        vals.append(ra.pec.evaluate(0))
    assert vals[0] == vals[1]


def test_play_off_holds_the_correction_and_clear_keeps_x():
    m, clock, hals = tracking_mount()
    ra = m.ra
    ra.pec_term(0, MOTOR_PN // 4, MOTOR_PD, 6 * 256, 0, 0)     # quarter motor period: 6.4 s
    ra.pec_config(8, 1)
    step(m, clock, hals, 300)
    assert ra.pec.applied
    ra.pec_config(8, 0)
    step(m, clock, hals, 1)
    held = ra.pec.nco.count
    step(m, clock, hals, 700)
    assert ra.pec.nco.count == held and not ra.pec.applied
    x = ra.x
    ra.pec_clear()
    step(m, clock, hals, 1)
    assert abs(ra.x - x) <= 2 and -1 <= ra.xd <= 1
    assert ra.pec_config(8, 1) == C.ERR_RANGE          # nothing to play


def test_correction_is_rate_limited_and_paused_outside_tracking():
    m, clock, hals = tracking_mount()
    ra = m.ra
    ra.pec_term(0, MOTOR_PN, MOTOR_PD, 32000, 0, 0)    # 125 pulses at shift 8
    ra.pec_config(8, 1)
    prev = ra.pec.nco.count
    for _ in range(50):
        step(m, clock, hals, 1)
        assert abs(ra.pec.nco.count - prev) <= MAX_HZ // 100 + 1
        prev = ra.pec.nco.count
    ra.goto_fixed(ra.x + 30000)
    step(m, clock, hals, 2)
    assert ra.mode == C.MODE_SLEWING and not ra.pec.applied


def test_refusals_change_nothing():
    m, clock, hals = tracking_mount()
    ra = m.ra
    assert ra.pec_term(12, MOTOR_PN, MOTOR_PD, 1, 1, 0) == C.ERR_RANGE          # no slot 12
    assert ra.pec_term(0, 1 << 29, 1, 1, 1, 0) == C.ERR_RANGE                   # period too long
    assert ra.pec_term(0, 100, 200, 1, 1, 0) == C.ERR_RANGE                     # below one pulse
    assert ra.pec_term(0, MOTOR_PN, 0, 1, 1, 0) == C.ERR_RANGE
    assert ra.pec_term(0, MOTOR_PN, MOTOR_PD, 40000, 0, 0) == C.ERR_RANGE       # not an s16
    assert ra.pec_term(0, MOTOR_PN, MOTOR_PD, 1, 1, 2) == C.ERR_RANGE           # unknown flag
    assert ra.pec_config(13, 0) == C.ERR_RANGE
    assert ra.pec_config(8, 2) == C.ERR_RANGE
    assert ra.pec.terms() == 0 and not ra.pec.playing
    # every slot at full scale: the sum stays a small int through the tick (< 2**20 units)
    for k in range(12):
        assert ra.pec_term(k, MOTOR_PN // (k + 1), MOTOR_PD, 32767, -32767, 0) == C.OK
    assert ra.pec_config(12, 1) == C.OK
    step(m, clock, hals, 20)
    assert abs(ra.pec.value) < (1 << 20) and ra.mode == C.MODE_TRACKING


class IndexHal(FakeHal):
    def __init__(self):
        FakeHal.__init__(self)
        self.edge = False

    def index(self):
        e = self.edge
        self.edge = False
        return e


def test_index_sensor_restarts_the_phase_of_its_terms():
    import profiles
    from axis.axis import Axis
    hal = IndexHal()
    ax = Axis(profiles.RA_DEFAULT, hal, "ra")
    ax.calibrated = True
    ax.mode = C.MODE_IDLE
    ax.x_offset = ax.cfg.x_rev // 4
    assert ax.pec_term(0, MOTOR_PN, MOTOR_PD, 256, 0, 1) == C.OK       # indexed
    assert ax.pec_term(1, MOTOR_PN, MOTOR_PD, 256, 0, 0) == C.OK       # from the count
    assert ax.pec.phi[0] != 0
    phi1 = ax.pec.phi[1]
    hal.edge = True
    ax.tick(10000)
    assert ax.pec.phi[0] == 0 and ax.pec.phi[1] == phi1
