"""The pymodbus host client against the unchanged firmware slave through a real pseudo-terminal."""

import os
import time
from fractions import Fraction

import pytest
import regmap as R
from axis import codes as C
from hostutil import wait

from host.link import CommandRefused, ModbusExceptionError
from host.link.errors import LinkDown
from host.wiring import board_client as BoardClient


def test_status_decodes_the_boards_state(virtual_board):
    b, srv = virtual_board
    with BoardClient(srv.pty_path) as c:
        s = c.read_status()
        assert s.protocol == R.PROTOCOL_VERSION and s.time_set
        with srv.lock:
            x_ra, ppr = b.ra.x, Fraction(b.ra.cfg.ppr_num, b.ra.cfg.ppr_den)
        assert abs(s.ra.x - x_ra) <= 2          # the board tracks on between the two looks
        assert s.ra.ppr == ppr and s.ra.calibrated and s.ra.mode_name == "idle"
        assert s.ra.calib_sigma_mas > 0


def test_commands_move_the_mount_and_refusals_are_named(virtual_board):
    b, srv = virtual_board
    with BoardClient(srv.pty_path) as c:
        c.set_tracking(True)
        assert wait(lambda: c.read_status().ra.mode_name == "tracking", 3)
        s0 = c.read_status()
        c.pulse_guide(R.GUIDE_WEST, 500)
        assert wait(lambda: not c.read_status().ra.guiding, 3)
        time.sleep(0.1)
        s1 = c.read_status()
        # sidereal 100 Hz for the elapsed time, plus 0.5 s of the 50 Hz guide rate = 25 pulses
        assert s1.ra.obj_rate_hz == 100
        with pytest.raises(CommandRefused) as e:
            c.goto_hadec(-324_000_000, 0)       # hour angle 18h: the reference point
        assert e.value.err == C.ERR_LIMIT and "software limits" in str(e.value)
        with pytest.raises(ValueError, match=r"duration_ms = 0 ms out of range 1..65535"):
            c.pulse_guide(R.GUIDE_WEST, 0)
        with pytest.raises(ValueError, match="ra_mas"):
            c.goto_radec(-1, 0)
        c.goto_hadec(-3_600_000 * 15, 10 * 3_600_000, track=True)    # HA -1h, Dec-axis +10 deg
        assert wait(lambda: c.read_status().ra.mode_name == "slewing", 2)
        c.abort()
        assert wait(lambda: c.read_status().ra.mode_name == "idle", 5)
        assert s1.ra.xt - s0.ra.xt >= 25


def test_modbus_exceptions_name_the_registers(virtual_board):
    b, srv = virtual_board
    with BoardClient(srv.pty_path) as c:
        with pytest.raises(ModbusExceptionError) as e:
            c.read_input(R.STATUS_COUNT - 10, 20)
        assert e.value.code == 2 and f"input registers {R.STATUS_COUNT - 10}..{R.STATUS_COUNT + 9}" in str(e.value)
        with pytest.raises(ModbusExceptionError) as e:
            c.write_holding(R.HR_UNIT_ID, [3])
        assert e.value.code == 2 and "illegal data address" in str(e.value)
        with pytest.raises(ModbusExceptionError) as e:
            c.write_holding(R.HR_CONFIG_RA, [0, 338])   # configuration locked
        assert e.value.code == 4
        assert c.read_input(R.IN_LAST_RESULT, 1)[0] == C.ERR_LOCKED


def test_tcp_transport_carries_the_same_frames(virtual_board):
    b, srv = virtual_board
    with BoardClient(tcp=("127.0.0.1", srv.tcp_port)) as c:
        s = c.read_status()
        assert s.protocol == R.PROTOCOL_VERSION
        assert c.watchdog_ms(2500) == 2500


def test_reconnects_when_the_port_goes_and_comes_back(virtual_board, tmp_path):
    b, srv = virtual_board
    link = tmp_path / "ttySKY0"
    os.symlink(srv.pty_path, link)
    c = BoardClient(str(link), timeout_s=0.2, reconnect_s=1.0).connect()
    assert c.read_status().protocol == R.PROTOCOL_VERSION
    c.close()                                   # the host closes its port mid-session
    assert c.read_status().protocol == R.PROTOCOL_VERSION     # and reopens it on the next call
    os.unlink(link)                             # the port disappears (USB adapter pulled)
    c.port.close()
    with pytest.raises(LinkDown):
        c.read_status()
    os.symlink(srv.pty_path, link)              # and comes back
    assert c.read_status().protocol == R.PROTOCOL_VERSION
    assert c.reconnects >= 2
    c.close()


def test_silent_host_stops_slew_keeps_tracking_then_carries_on(virtual_board):
    b, srv = virtual_board
    with BoardClient(srv.pty_path) as c:
        c.watchdog_ms(1000)
        c.set_tracking(True)
        assert wait(lambda: c.read_status().ra.mode_name == "tracking", 3)
        c.goto_hadec(3 * 54_000_000, 20 * 3_600_000, track=True)     # 3 h away: ~45 s of slewing
        assert wait(lambda: c.read_status().ra.mode_name == "slewing", 2)
    time.sleep(2.5)                              # the host is silent (crashed, cable pulled)
    with srv.lock:
        assert b.ra.mode == C.MODE_TRACKING and b.ra.reason == C.REASON_COMM_TIMEOUT
        assert b.ra.v_hz == b.ra.cfg.track_hz
    with BoardClient(srv.pty_path) as c:        # the host comes back and carries on
        s = c.read_status()
        assert s.comm_timeout and s.ra.reason_name == "host silent during slew"
        assert not c.read_status().comm_timeout # reported once
        c.goto_hadec(0, 20 * 3_600_000, track=True)
        assert wait(lambda: c.read_status().ra.mode_name == "slewing", 2)
        assert c.read_status().ra.reason == C.REASON_NONE
        c.abort()


def test_configuration_round_trip_over_the_link(virtual_board):
    b, srv = virtual_board
    with BoardClient(srv.pty_path) as c:
        ra, dec = c.read_config()
        assert ra["worm_ratio"] == 338 and dec["ref_angle_mdeg"] == -100000
        bad = dict(ra, tick_ms=0)
        with pytest.raises(ValueError, match=r"ra.tick_ms = 0 out of range 1..100"):
            c.write_config(bad, dec)
        c.write_config(dict(ra, accel_mdeg_s2=600), dec)
        s = c.read_status()
        assert s.config_pending
        assert c.read_config(staged=True)[0]["accel_mdeg_s2"] == 600     # stored, for the next start
        assert c.read_config()[0]["accel_mdeg_s2"] == ra["accel_mdeg_s2"]   # what runs now
    with srv.lock:
        assert b.store.seq == 1


def test_pec_and_backlash_commands_over_the_link(virtual_board):
    b, srv = virtual_board
    with BoardClient(srv.pty_path) as c:
        with pytest.raises(CommandRefused) as e:
            c.pec_config(0, 8, True)                 # nothing loaded: refused, named
        assert e.value.err == C.ERR_RANGE
        c.pec_term(0, 0, Fraction(112000 * 46, 2021), 5 * 256, 0)       # 5 pulses at the motor period
        c.pec_config(0, 8, True)
        c.set_backlash(1, 27, 2000)
        c.set_tracking(True)
        assert wait(lambda: c.read_status().ra.pec_applied, 3)
        with srv.lock:
            m0 = b.ra.hal.count() + b.ra.x_offset
        s = c.read_status()
        with srv.lock:
            m1 = b.ra.hal.count() + b.ra.x_offset
        assert s.ra.pec_playing and s.dec.backlash_set and not s.ra.backlash_set
        assert m0 - 1 <= s.ra.motor <= m1 + 1        # M = X + (M - X), bracketed: the axis moves on
        with pytest.raises(ValueError, match="slot"):
            c.pec_term(0, 12, 5000, 1, 1)
        with pytest.raises(ValueError, match="at least 2 pulses"):
            c.pec_term(0, 0, Fraction(1, 2), 1, 1)
        with pytest.raises(ValueError, match="take-up rate"):
            c.set_backlash(1, 10, 0)
        c.pec_clear(0)
        assert wait(lambda: not c.read_status().ra.pec_playing, 3)
        c.set_tracking(False)
