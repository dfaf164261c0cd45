"""Motion safety under random commands: the reference point is never crossed.

500 random sequences of gotos (a third of them outside the software limits,
many close to them), aborts, tracking on/off, Syncs and limit-switch trips on
the simulated board.  Checked at every control tick: the true axis angle
stays strictly between the reference point's two sides (0 < angle < 360 deg
past it), the machine counter stays inside the software limits, and no target
outside the limits is ever accepted (refused with ERR_LIMIT, never clipped).
"""

import random

from axis import codes as C


def test_random_goto_abort_sequences_never_cross_reference(sim_board):
    b = sim_board
    rng = random.Random(1000)
    stats = {"accepted": 0, "refused_limit": 0, "toward_limit": 0, "trips": 0, "aborts": 0}
    lowest = {"ra": 1e9, "dec": 1e9}
    highest = {"ra": -1e9, "dec": -1e9}

    def watch(bd):
        for name in ("ra", "dec"):
            a = bd.true_angle_arcsec(name)
            lowest[name] = min(lowest[name], a)
            highest[name] = max(highest[name], a)
            assert 0 < a < 1_296_000, f"{name} crossed the reference point: {a:.1f} arcsec"
            ax = getattr(bd.mount, name)
            assert ax.cfg.x_min - 1 <= ax.x <= ax.cfg.x_max + 1, f"{name} X={ax.x} beyond the limits"

    b.observers.append(watch)
    for seq in range(500):
        if seq % 100 == 0:
            # park both axes near a random end of the travel, so the random walk works there
            b.mount.sync_ha(0)
            for nm in ("ra", "dec"):
                a = getattr(b.mount, nm)
                sw = b.parts[nm].switches
                sw.forced_pos = sw.forced_neg = False
                a.abort()
                b.run_until(lambda bd, a=a: a.mode != C.MODE_STOPPING, 60)
                edge = a.cfg.x_min + 2000 if rng.random() < 0.5 else a.cfg.x_max - 2000
                if a.goto_fixed(edge) == C.OK:
                    b.run_until(lambda bd, a=a: a.mode in (C.MODE_IDLE, C.MODE_LIMIT, C.MODE_FAULT), 400)
        name = rng.choice(("ra", "ra", "dec"))
        ax = getattr(b.mount, name)
        sw = b.parts[name].switches
        cfg = ax.cfg
        r = rng.random()
        if r < 0.55:
            kind = rng.random()
            if kind < 0.33:                          # well outside, on either side
                x = rng.choice((rng.randint(-cfg.x_rev // 4, cfg.x_min - 1),
                                rng.randint(cfg.x_max + 1, cfg.x_rev + cfg.x_rev // 4)))
            elif kind < 0.66:                        # near a limit, inside or just outside
                edge = rng.choice((cfg.x_min, cfg.x_max))
                x = edge + rng.randint(-3000, 3000)
            else:
                x = rng.randint(cfg.x_min, cfg.x_max)
            err = ax.goto_tracking(x) if (name == "ra" and rng.random() < 0.5) else ax.goto_fixed(x)
            inside = cfg.x_min <= x <= cfg.x_max
            if err == C.OK:
                assert inside, f"accepted out-of-limit target {x}"
                assert ax.obj.count == x
                stats["accepted"] += 1
            elif err == C.ERR_LIMIT:
                assert not inside
                stats["refused_limit"] += 1
            elif err == C.ERR_TOWARD_LIMIT:
                stats["toward_limit"] += 1
            else:
                assert err in (C.ERR_FAULT,), C.ERR_NAMES[err]
        elif r < 0.70:
            ax.abort()
            stats["aborts"] += 1
        elif r < 0.80:
            ax.set_tracking(rng.random() < 0.5)
        elif r < 0.90:
            # a limit-switch trip (bounce or a real trip) for a while
            if rng.random() < 0.5:
                sw.forced_pos = True
            else:
                sw.forced_neg = True
            stats["trips"] += 1
        else:
            b.mount.sync_ha(rng.randint(-600_000_000, 600_000_000))
        b.run(rng.uniform(0.05, 3.0) if rng.random() < 0.9 else rng.uniform(3.0, 30.0))
        if rng.random() < 0.5:
            sw.forced_pos = sw.forced_neg = False
    print(
        "random sequences:",
        stats,
        "true angle range: RA {:.2f}..{:.2f} deg, Dec {:.2f}..{:.2f} deg".format(
            lowest["ra"] / 3600, highest["ra"] / 3600, lowest["dec"] / 3600, highest["dec"] / 3600
        ),
    )
    assert stats["refused_limit"] > 100 and stats["accepted"] > 100 and stats["trips"] > 50
    # the sequences really went to both ends of the travel
    for name in ("ra", "dec"):
        assert lowest[name] < 15 * 3600 and highest[name] > 345 * 3600


def test_tracking_into_the_limit_stops_there(sim_board):
    b = sim_board
    ra = b.ra
    cfg = ra.cfg
    start = cfg.x_max - cfg.mdeg_to_pulses(500)       # 0.5 deg = 2 min of tracking before the limit
    assert ra.goto_fixed(start) == C.OK
    b.run_until(lambda bd: ra.mode == C.MODE_IDLE, 400)
    assert ra.set_tracking(True) == C.OK
    b.run(200)
    assert ra.mode == C.MODE_LIMIT and ra.reason == C.REASON_SOFT_MAX
    assert cfg.x_max - 1 <= ra.x <= cfg.x_max
    assert ra.v_hz == 0
    assert b.true_angle_arcsec("ra") < b.ra_sim.switch_pos_deg * 3600


def test_limit_switch_stops_within_braking_distance(sim_board):
    b = sim_board
    dec = b.dec
    cfg = dec.cfg
    sw = b.parts["dec"].switches
    # a mis-set software limit: put the switch inside the travel, then slew at full speed into it
    sw.pos_arcsec = b.true_angle_arcsec("dec") + 10 * 3600
    assert dec.goto_fixed(cfg.x_max) == C.OK
    trip_at = []
    b.observers.append(lambda bd: trip_at.append(bd.true_angle_arcsec("dec"))
                       if not trip_at and sw.pos(bd.true_angle_arcsec("dec")) else None)
    b.run(30)
    assert trip_at, "switch never reached"
    assert dec.mode == C.MODE_LIMIT and dec.reason == C.REASON_SWITCH_POS
    travel_after_trip = b.true_angle_arcsec("dec") - trip_at[0]
    v = cfg.slew_hz
    braking = (v * v / (2 * cfg.brake_hz_s) + 2 * v * cfg.tick_ms / 1000) * 1_296_000 / cfg.x_rev
    print(f"after the switch: {travel_after_trip:.1f} arcsec travelled (braking distance {braking:.1f} arcsec)")
    assert 0 < travel_after_trip <= braking
    assert dec.goto_fixed(dec.x + 1000) == C.ERR_TOWARD_LIMIT
    assert dec.goto_fixed(dec.x - cfg.mdeg_to_pulses(20000)) == C.OK
    b.run(40)
    assert dec.reason == C.REASON_NONE and dec.mode == C.MODE_IDLE
