"""The whole stack in virtual time: board + bridge + guider give the same figures every run
(a digest of them), and a host that stalls 0-300 ms before every request lands and tracks where an
unstalled one does, to 0.1" on the simulated drives' true axis angles."""

import math

import pytest

from sim.scenarios.whole_stack import simulate


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    return simulate(120, seed=1, host_delay_ms=0, work_dir=str(tmp_path_factory.mktemp("clean")))


def test_the_same_run_twice_gives_the_same_digest_and_another_seed_another(clean, tmp_path):
    again = simulate(120, seed=1, host_delay_ms=0, work_dir=str(tmp_path / "a"))
    print(f"\ndigest {clean['digest']} ({clean['sim_per_wall']:.0f}x real time)")
    assert again["digest"] == clean["digest"]
    assert again["guided_rms_arcsec"] == clean["guided_rms_arcsec"]
    other = simulate(120, seed=2, host_delay_ms=0, work_dir=str(tmp_path / "b"))
    assert other["digest"] != clean["digest"]


def test_a_stalling_host_lands_and_tracks_where_a_prompt_one_does(clean, tmp_path):
    stalled = simulate(120, seed=1, host_delay_ms=300, work_dir=str(tmp_path / "s"))
    for key in ("landed_true_axes_arcsec", "guided_true_axes_arcsec"):
        d = [abs(a - b) for a, b in zip(stalled[key], clean[key])]
        print(f"{key}: {d[0]:.3f}\" / {d[1]:.3f}\" apart")
        assert max(d) < 0.1, (key, d)
    for r in (clean, stalled):
        assert max(abs(e) for e in r["landing_reading_error_arcsec"]) < 0.2
        # the deliberate drift (0.3"/s RA, 0.1"/s Dec) held by 2 s pulses at 0.7 gain: ~0.9"
        assert r["guide_pulses"] > 60 and r["guided_max_arcsec"] < 1.5 and math.isfinite(r["guided_rms_arcsec"])
