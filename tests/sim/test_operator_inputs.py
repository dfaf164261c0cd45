"""The ST-4 guide port and the hand pad on the simulated board: the unchanged firmware
(guide/inputs.py) sampling the simulated expander's pins (sim/hal.py SimOperatorIo) each tick."""

import random

import pytest
import regmap as R
from axis import codes as C

ST4_W, ST4_E, ST4_N, ST4_S = 0, 1, 2, 3          # input bit numbers (regmap.INP_*)
PAD_W, PAD_E, PAD_N, PAD_S, PAD_RATE = 4, 5, 6, 7, 8


def _tracking(b, seconds=3.0):
    assert b.mount.set_tracking(True) == C.OK
    b.run(seconds)
    assert b.ra.mode == C.MODE_TRACKING and b.dec.mode == C.MODE_TRACKING


@pytest.mark.parametrize("bit,axis,sign", [(ST4_W, "ra", 1), (ST4_E, "ra", -1), (ST4_N, "dec", 1),
                                           (ST4_S, "dec", -1)])
def test_an_st4_press_of_two_seconds_moves_guide_rate_times_two_seconds(sim_board, bit, axis, sign):
    b = sim_board
    _tracking(b)
    ax = getattr(b.mount, axis)
    g = ax.guide
    rate = g.rate_hz + g.rate_frac / g.rate_den          # pulses/s
    g0 = ax.guide_count()
    t0 = b.clock.t_us + 3_000                            # between two ticks
    b.advance_to(t0)
    b.operator_io.press(bit, 2_000_000)                  # the camera's relay, 2.000 s
    b.run(0.5)
    assert ax.guide.held and b.mount.operator.levels == 1 << bit
    b.run(3.0)
    moved = ax.guide_count() - g0
    want = sign * rate * 2.0
    print(f"\nST-4 {R.INPUT_BIT_NAMES[bit]} 2.000 s: guide counter {moved} pulses, want {want:.2f}")
    assert abs(moved - want) <= 1.0                      # within one pulse
    # the axis followed its object counter, which carries the guide displacement
    assert abs(ax.obj.count - ax.x) <= 2
    # the pin's edges, board-dated, as the firmware sampled them
    edges = [e for e in b.operator_io.edges if e[1] == bit]
    assert [e[2] for e in edges] == [True, False] and edges[1][0] - edges[0][0] == 2_000_000
    assert not ax.guide.held and ax.mode == C.MODE_TRACKING


def test_both_directions_of_one_axis_are_none_and_a_long_series_loses_nothing(sim_board):
    b = sim_board
    _tracking(b)
    ra = b.ra
    g0 = ra.guide_count()
    io = b.operator_io
    io.press(ST4_W)
    b.run(0.5)
    io.press(ST4_E)                                      # both: none
    b.run(1.0)
    mid = ra.guide_count()
    assert not ra.guide.held
    io.release(ST4_E)                                    # W alone again: guides on
    b.run(0.5)
    io.release(ST4_W)
    b.run(0.2)
    rate = ra.guide.rate_hz
    assert abs((mid - g0) - rate * 0.5) <= 1 and abs((ra.guide_count() - mid) - rate * 0.5) <= 1
    # 40 presses of 0.3 s at random phases to the tick: each within one pulse, and no bias - the
    # sub-pulse phase is kept between presses, a press is quantised to the tick that sees it only
    rng = random.Random(38)
    errors = []
    for _ in range(40):
        b.advance_to(b.clock.t_us + rng.randrange(10_000))
        g1 = ra.guide_count()
        io.press(ST4_W, 300_000)
        b.advance_to(b.clock.t_us + 500_000)             # the board's ticks keep their phase
        errors.append((ra.guide_count() - g1) - rate * 0.3)
    print(f"\n40 ST-4 presses of 0.3 s: error per press {min(errors):+.1f}..{max(errors):+.1f} pulses, "
          f"mean {sum(errors) / 40:+.3f}")
    assert max(abs(e) for e in errors) <= 1.0 and abs(sum(errors) / 40) < 0.15


def test_a_press_while_slewing_parked_or_off_is_ignored_counted_and_reported(sim_board):
    b = sim_board
    op = b.mount.operator
    io = b.operator_io
    assert b.mount.goto_axes(b.ra.x + 400_000, b.dec.x, True) == C.OK
    b.step()
    g0 = b.ra.guide_count()
    io.press(ST4_W)
    b.run(0.3)
    assert op.refused == 1 and op.last_refusal == (ST4_W << 8) | C.ERR_BUSY
    b.run_until(lambda bd: bd.ra.mode == C.MODE_TRACKING, 60)
    b.run(1.0)
    assert b.ra.guide_count() == g0                       # still held, still ignored: edges only
    io.release(ST4_W)
    # switched off (the bridge does so on an alt-az mount)
    assert b.mount.set_inputs(False, True, 1) == C.OK
    io.press(ST4_N, 500_000)
    b.run(1.0)
    assert op.refused == 2 and op.last_refusal == (ST4_N << 8) | C.ERR_INPUT_OFF
    assert b.mount.set_inputs(True, True, 3) == C.ERR_RANGE
    # the pad on an uncalibrated or parked axis: refused with that reason
    assert b.mount.abort() == C.OK
    b.run_until(lambda bd: bd.ra.mode == C.MODE_IDLE and bd.dec.mode == C.MODE_IDLE, 60)
    assert b.mount.park() == C.OK
    b.run_until(lambda bd: bd.ra.mode == C.MODE_PARKED and bd.dec.mode == C.MODE_PARKED, 300)
    x = b.ra.x
    io.press(PAD_W, 1_000_000)
    b.run(1.5)
    assert op.last_refusal == (PAD_W << 8) | C.ERR_PARKED and b.ra.x == x


def _braking_pulses(ax, v_hz):
    return v_hz * v_hz / (2 * ax.cfg.accel_hz_s)


@pytest.mark.parametrize("rate", [R.PAD_RATE_GUIDE, R.PAD_RATE_CENTRE, R.PAD_RATE_SLEW])
def test_a_hand_pad_press_moves_at_its_rate_and_brakes_to_rest_at_the_release(sim_board, rate):
    b = sim_board
    ra = b.ra
    assert b.mount.set_inputs(True, True, rate) == C.OK
    want = ra.pad_hz(rate)
    x0 = ra.x
    b.operator_io.press(PAD_E)                           # at rest: no sky rate under it
    b.run(8.0)
    assert ra.pad_moving() and abs(ra.v_hz + want) <= 1  # at speed
    xr = ra.x
    b.operator_io.release(PAD_E)
    b.step()
    if want > ra.cfg.dv_tick_hz:                         # braking takes more than the tick
        assert ra.mode == C.MODE_STOPPING and ra.pad_moving()
    b.run_until(lambda bd: bd.ra.mode == C.MODE_IDLE, 60)
    over = xr - ra.x
    print(f"\npad {R.PAD_RATE_NAMES[rate]} {want} pulses/s: moved {x0 - xr}, braked in {over} pulses")
    # v^2/2a, plus the tick that sees the release and half a tick of the ramp's steps (v dt/2)
    assert 0 <= over <= _braking_pulses(ra, want) + 1.5 * want * ra.cfg.tick_ms / 1000 + 2
    assert not ra.pad_moving() and ra.v_hz == 0
    b.run(1.0)
    assert ra.x == b.ra.x and ra.mode == C.MODE_IDLE      # at rest: no return to the release point


def test_the_pad_while_tracking_moves_against_the_sky_and_tracks_on_after(sim_board):
    b = sim_board
    _tracking(b)
    dec = b.dec
    b.mount.set_inputs(True, True, R.PAD_RATE_CENTRE)
    x0 = dec.x
    b.operator_io.press(PAD_N, 3_000_000)
    b.run(6.0)
    assert dec.mode == C.MODE_TRACKING and not dec.pad_moving() and b.ra.mode == C.MODE_TRACKING
    assert dec.x - x0 > 0.8 * dec.pad_hz(R.PAD_RATE_CENTRE) * 3.0
    # the rate key steps the rate: centre -> slew -> guide
    b.operator_io.press(PAD_RATE, 100_000)
    b.run(0.3)
    b.operator_io.press(PAD_RATE, 100_000)
    b.run(0.3)
    assert b.mount.operator.pad_rate == R.PAD_RATE_GUIDE


def test_the_pad_stops_at_the_software_limit_and_a_silent_host_does_not_stop_it(sim_board):
    b = sim_board
    ra = b.ra
    b.mount.set_inputs(True, True, R.PAD_RATE_SLEW)
    assert b.mount.goto_axes(ra.cfg.x_max - 600_000, b.dec.x, False) == C.OK
    b.run_until(lambda bd: bd.ra.mode == C.MODE_IDLE, 600)
    b.operator_io.press(PAD_W)                           # toward the upper limit, held
    b.run(1.0)
    assert ra.pad_moving() and ra.mode == C.MODE_SLEWING
    b.mount.ra.stop_slew(C.REASON_COMM_TIMEOUT)          # the comms watchdog: not the pad's move
    b.step()
    assert ra.pad_moving() and ra.mode == C.MODE_SLEWING and ra.v_hz > 0
    b.run(60.0)
    assert ra.x <= ra.cfg.x_max and ra.v_hz == 0
    b.operator_io.release(PAD_W)
    b.run(1.0)
    assert ra.x <= ra.cfg.x_max


def test_an_expander_that_stops_answering_releases_everything(sim_board):
    b = sim_board
    ra = b.ra
    b.operator_io.press(PAD_W)
    b.run(3.0)
    assert ra.pad_moving()
    b.operator_io.reachable = False
    b.step()
    assert ra.mode == C.MODE_STOPPING and b.mount.operator.levels == R.INP_UNREACHABLE
    b.run_until(lambda bd: bd.ra.mode == C.MODE_IDLE, 60)
