"""The calibrator's per-code records give exactly the edges that keeping every reading would
(seed 000 §4.3, P0-2): the first reading past each boundary and the last one before it, with
the code flickering near the boundaries, both directions (both lanes)."""

from fw_fakes import Lcg, make_mount


def _passes(cal, rng, direction, noise_pulses, x0):
    """Drive a calibration: X from x0 out by the travel and back, 37 pulses a tick; the code
    read with a uniform +-noise_pulses error. Returns every (count, code) of each pass."""
    cfg = cal.cfg
    codes = cfg.abs_codes
    offset = x0 - 1000               # machine X = count + offset
    count = 1000
    cal.start(count, direction)
    seen = ([], [])
    d = direction
    while True:
        noisy = count + offset + rng.below(2 * noise_pulses + 1) - noise_pulses
        code = ((noisy - cfg.abs_zero_pulses) * codes // cfg.x_rev) % codes
        p = 0 if cal.phase == 1 else 1
        seen[p].append((count, code))
        d = cal.sample(count, code)
        if d == 0:
            return seen
        count += 37 * d


def _reference_edges(samples, d, codes):
    """Every reading kept: first reading at or past each boundary, last one before it."""
    half = codes >> 1
    code_first = samples[0][1]
    steps = ((samples[-1][1] - code_first) * d) % codes
    out = []
    if steps >= half:
        return out
    for i in range(2, steps):
        b = (code_first + i) % codes if d > 0 else (code_first - i + 1) % codes
        seen = None
        before = None
        for count, code in samples:
            past = (code - b) % codes < half if d > 0 else (b - 1 - code) % codes < half
            if past:
                if seen is None:
                    seen = count
            else:
                before = count
        if seen is not None and before is not None:
            out.append((b, (seen + before) // 2))
    return out


def _check(direction, noise_codes_pct, seed):
    m = make_mount(calibrated=False)[0]
    cal = m.ra.calib
    cfg = cal.cfg
    rng = Lcg(seed)
    noise = cal.code_pulses * noise_codes_pct // 100
    x0 = cfg.x_rev // 3 + rng.below(cal.code_pulses)
    fwd, back = _passes(cal, rng, direction, noise, x0)
    want_f = _reference_edges(fwd, direction, cfg.abs_codes)
    want_b = _reference_edges(back, -direction, cfg.abs_codes)
    assert cal._edges(0) == want_f
    assert cal._edges(1) == want_b
    assert len(want_f) >= cfg.calib_edges - 1 and len(want_b) >= cfg.calib_edges - 1
    assert cal.solve()
    return cal


def test_edges_equal_every_reading_kept_forward_and_back():
    for seed in (1, 2, 3):
        _check(1, 40, seed)
        _check(-1, 40, seed)


def test_edges_equal_every_reading_kept_without_noise_and_with_heavy_noise():
    _check(1, 0, 7)
    _check(-1, 150, 8)      # flicker over three codes: codes beyond the slots are clamped


def test_the_offset_found_is_the_true_one_within_the_noise():
    m = make_mount(calibrated=False)[0]
    cal = m.ra.calib
    rng = Lcg(11)
    x0 = cal.cfg.x_rev // 2
    _passes(cal, rng, 1, cal.code_pulses * 30 // 100, x0)
    assert cal.solve()
    # counts started at 1000 for X = x0: the true offset is x0 - 1000
    assert abs(cal.offset_pulses - (x0 - 1000)) <= cal.code_pulses // 20 + 37
    assert cal.edges_used >= 2 * (cal.cfg.calib_edges - 1)
