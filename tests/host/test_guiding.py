"""PulseGuide through Alpaca, ConformU's extended pulse-guide test and rate-offset runs.

ConformU's runs drive the bridge's Alpaca telescope member by member in virtual time
(sim/vstack.py's VAlpaca: the same parsing and replies, no HTTP), so that slews to hour
angles +-9 h take no wall time; what is measured is the board's own exact counters (machine X,
object counter X_t).  The refusals go over HTTP with alpyca, as PHD2's requests do.
"""

from fractions import Fraction

import pytest
from alpaca import exceptions as AE
from alpaca.telescope import GuideDirections as G
from hostutil import alpaca_stack, fast_board, vobservatory, wait


@pytest.fixture
def fast_stack(tmp_path):
    # the slews to the test positions are not the subject: the fast-slewing board, mechanics kept
    with alpaca_stack(tmp_path, seed=21, speed=10, board=fast_board(seed=21, clean_mechanics=False)) \
            as (b, srv, mount, server, T):
        T.Connected = True
        T.Tracking = True
        yield b, srv, mount, T


@pytest.fixture
def vfast(tmp_path):
    vs, T, _, _ = vobservatory(tmp_path, fast_board(seed=21, clean_mechanics=False), seed=21)
    T.Connected = True
    T.Tracking = True
    return vs, T


def snapshot(b):
    # the counters change at control ticks: time them by the last tick, not the clock now
    return (b.ra.x, b.dec.x, b.ra.obj.count, b.dec.obj.count, b.ra.guide.nco.count,
            b.dec.guide.nco.count, b._last_tick_us, b.dec.x - b.dec.obj.count)


@pytest.mark.parametrize("ha_h", [-9, 9, -3, 3])
def test_conformu_extended_pulse_guide(vfast, ha_h):
    vs, T = vfast
    b = vs.board
    ra = (T.SiderealTime - ha_h) % 24
    T.SlewToCoordinatesAsync(ra, 60.0)          # circumpolar here: above the horizon at +-9 h
    assert vs.until(lambda: not T.Slewing, 600)
    side = T.SideOfPier
    assert side == (1 if ha_h < 0 else 0)      # east of the meridian: through the pole
    guide_ra = Fraction(b.ra.guide.rate_hz) + Fraction(b.ra.guide.rate_frac, b.ra.guide.rate_den)
    guide_dec = Fraction(b.dec.guide.rate_hz) + Fraction(b.dec.guide.rate_frac, b.dec.guide.rate_den)
    for d, axis, sign in ((G.guideNorth, "dec", +1), (G.guideSouth, "dec", -1),
                          (G.guideEast, "ra", -1), (G.guideWest, "ra", +1)):
        s0 = snapshot(b)
        T.PulseGuide(d, 5000)
        assert T.IsPulseGuiding
        assert vs.until(lambda: not T.IsPulseGuiding, 200)
        vs.poll(3.0)                             # the axes settle on the target
        s1 = snapshot(b)
        dt_s = Fraction(s1[6] - s0[6], 1_000_000)
        expected = (guide_ra if axis == "ra" else guide_dec) * 5
        if axis == "ra":
            guided = s1[4] - s0[4]
            moved = (s1[0] - s0[0]) - (s1[2] - s0[2] - guided)     # X minus the sidereal part
            other = s1[1] - s0[1]
            assert sign * guided > 0
            sky_sign = sign
        else:
            guided = s1[5] - s0[5]
            moved = s1[1] - s0[1]
            other = (s1[0] - s0[0]) - (s1[2] - s0[2])               # RA: nothing but sidereal
            # the Dec axis runs the other way through the pole
            sky_sign = sign if side == 0 else -sign
            assert sky_sign * guided > 0
        assert abs(abs(guided) - expected) <= 1, (d, guided, float(expected))
        assert abs(moved - guided) <= 1, (d, moved, guided)          # the axis followed, within a pulse
        assert abs(other) <= 1, (d, other)                           # no cross-axis movement
        assert float(dt_s) >= 5


def test_pulse_during_slew_refused_and_overlap_allowed(fast_stack):
    b, srv, mount, T = fast_stack
    T.PulseGuide(G.guideWest, 3000)
    T.PulseGuide(G.guideNorth, 3000)             # RA and Dec pulses overlap
    with srv.lock:
        assert b.ra.guide.remaining_us > 0 and b.dec.guide.remaining_us > 0
    assert wait(lambda: not T.IsPulseGuiding, 20)
    T.SlewToCoordinatesAsync((T.SiderealTime - 2) % 24, 10.0)
    with pytest.raises(AE.InvalidOperationException) as e:
        T.PulseGuide(G.guideEast, 500)
    assert "slewing" in str(e.value)
    T.AbortSlew()


@pytest.mark.parametrize("arcsec_s", [0.05, 40.0])
def test_rate_offsets(vfast, arcsec_s):
    """ConformU's rate-offset runs: RA and Dec offsets of 0.05"/s and 40"/s for 10 s."""
    vs, T = vfast
    b = vs.board
    T.RightAscensionRate = arcsec_s / 15 * 0.9972695677   # seconds of RA per sidereal second
    T.DeclinationRate = arcsec_s                           # arcsec per SI second
    vs.poll(3.0)
    s0 = snapshot(b)
    vs.poll(10.0)
    s1 = snapshot(b)
    dt_s = (s1[6] - s0[6]) / 1e6
    ppr_ra = b.ra.cfg.ppr_num / b.ra.cfg.ppr_den
    ppr_dec = b.dec.cfg.ppr_num / b.dec.cfg.ppr_den
    track = b.ra.cfg.track_hz
    # RA: the object counter runs slower than sidereal by the offset (RA grows, HA lags)
    ra_arcsec = ((s1[2] - s0[2]) - track * dt_s) / ppr_ra * 1_296_000
    dec_arcsec = (s1[3] - s0[3]) / ppr_dec * 1_296_000
    want = arcsec_s * dt_s
    print(f"offset {arcsec_s}\"/s for {dt_s:.2f} s: RA {-ra_arcsec:.3f}\" Dec {dec_arcsec:.3f}\" (want {want:.3f}\")")
    assert abs(-ra_arcsec - want) <= 0.3
    assert abs(dec_arcsec - want) <= 0.3
    T.RightAscensionRate = 0
    T.DeclinationRate = 0
