"""A sky slew lands once: the bridge judges the landing against the target at the instant
the status describes, so the hour angle's 15"/s between that tick and a command's arrival does not
read as a miss; one touch-up for the refraction that changed during a long slew, not three.
Virtual time (sim/vstack.py)."""

import math

import regmap as R

from sim.vstack import UTC0, vstack


def test_a_long_slew_lands_with_at_most_one_touch_up_and_on_the_target(tmp_path):
    vs = vstack(tmp_path, seed=5)
    m = vs.mount
    sent = []
    command = vs.link.command

    def counting(code, *args):
        if code in (R.CMD_GOTO_RADEC, R.CMD_GOTO_HADEC):
            sent.append(code)
        return command(code, *args)
    vs.link.command = counting
    m.set_tracking(True)
    vs.poll(2.0)
    ra_h = (m.astro.last_rad(UTC0) * 12 / math.pi + 2.0) % 24       # two hours east: a 150 s slew
    m.slew_to_apparent(ra_h, 30.0)
    assert vs.until(lambda: m.motion.live_intent() is None and m.refresh().ra.mode_name == "tracking", 400)
    assert 1 <= len(sent) <= 2, sent                     # the goto and at most one touch-up
    vs.poll(3.0)
    pt = m.pointing(m.status, m.status_utc)
    err = math.hypot(math.remainder(pt.ra_app - math.radians(ra_h * 15), 2 * math.pi) * math.cos(pt.dec_app),
                     pt.dec_app - math.radians(30.0)) * 206264.806
    assert err <= m.slews.landing_arcsec, err
