"""The XIP cache model of the emulated RP2040 (tests/rp2/runner/xip.mjs) against the datasheet's
figures: 16 kB, two-way set-associative, 8-byte lines; a miss costs the QSPI line fetch boot2 sets
up (quad-I/O continuous read: 28 SCK at CLKDIV 2 = 56 system clocks). A loop that fits the cache
runs at hit cost after its first pass; one larger than 16 kB pays misses on every pass; the
no-allocate alias never fills the cache, the no-cache aliases always go to the flash."""

import json
import os
import shutil
import subprocess

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
CHECK = os.path.join(HERE, "runner", "xip_check.mjs")


@pytest.fixture(scope="module")
def r():
    if shutil.which("node") is None:
        pytest.skip("no node")
    out = subprocess.run(["node", CHECK], capture_output=True, text=True, timeout=60, check=True).stdout
    return json.loads(out)


def test_a_miss_costs_the_qspi_line_fetch(r):
    assert r["miss_cycles"] == (6 + 2 + 4 + 16) * 2 == 56      # address, mode, dummy, 64 bits; CLKDIV 2


def test_a_loop_that_fits_runs_at_hit_cost_after_its_first_pass(r):
    assert r["fits_4k"][0] == {"misses": 4096 // 8, "extra_cycles": 512 * 56}   # one miss per 8-byte line
    assert r["fits_4k"][1] == {"misses": 0, "extra_cycles": 0}
    assert r["fits_16k"][0]["misses"] == 16384 // 8                          # the whole cache, once
    assert r["fits_16k"][1:] == [{"misses": 0, "extra_cycles": 0}] * 2


def test_a_loop_larger_than_the_cache_pays_misses_every_pass(r):
    # 20 kB = 2560 lines over 1024 sets of two ways: 512 sets hold three lines and thrash (every
    # access a miss under LRU), 512 hold two and hit
    assert r["over_20k"][0]["misses"] == 2560
    assert r["over_20k"][1]["misses"] == r["over_20k"][2]["misses"] == 512 * 3


def test_the_aliases_behave_as_the_datasheet_says(r):
    assert [p["misses"] for p in r["noalloc"]] == [512, 512]      # looked up, never allocated
    assert r["then_alloc"][0]["misses"] == 128                     # the caching alias fills it ...
    assert r["noalloc_after"][0]["misses"] == 0                    # ... and the no-allocate alias hits
    assert [p["extra_cycles"] for p in r["nocache"]] == [512 * 56] * 2
    assert r["nocache_noalloc"][0]["extra_cycles"] == 512 * 56
    assert r["nocache_stats"]["hits"] == 0 and r["nocache_stats"]["uncached"] == 1536
    assert r["after_flush"][0]["misses"] == 128                    # a flush empties it
