"""Seed 001 reproduced with the firmware's planners: the node model, Table 1 within 3 counts on
the consistent rows, Tables 3 and 4 within 2 %, and the optimal planner beating the paper."""

import argparse
import json

import pytest

from host.tools import fast_nodes as fn
from host.tools.__main__ import main


@pytest.fixture(scope="module")
def result():
    return fn.run(argparse.Namespace(table="all", horizon=8, grid=0.1))


def test_node_model(result):
    m = result["model"]
    assert abs(m["max_speed_mm_s"] - 0.6992) < 0.0002
    # Table 2: the paper's first four bins, and its 0.6-0.7 bin (its "0.5-0.6" column is 0.4-0.5)
    # Table 2 by the paper's v = dr/dt at t = 1..7200 s: every printed count exactly (its "0.5-0.6"
    # column is the 0.4-0.5 bin; the 0.5-0.6 count, 259, is not printed)
    assert m["table2_counts"] == [1987, 3170, 962, 303, 278, 259, 241]
    # by the backward difference two bins miss by 1-2: six seconds sit on a bin edge, the 0.5 mm/s
    # one at t = 6701 s is what makes 258 instead of 259
    assert m["table2_counts_by_difference"] == [1987, 3169, 964, 303, 278, 258, 241]
    edges = {e: t for t, d, v, e in m["table2_edge_samples"]}
    assert edges[0.5] == 6701 and len(m["table2_edge_samples"]) == 6


def test_dr_dt_is_the_derivative_of_eq7():
    for t in (300.0, 1800.0, 3600.0, 7199.0):
        h = 0.5                                  # r ~ 3e5 mm changes by < 1 mm a second: no tiny steps
        numeric = abs(fn.radius_mm(t + h) - fn.radius_mm(t - h)) / (2 * h)
        assert fn.speed_mm_s(t) == pytest.approx(numeric, rel=1e-5)
    assert fn.speed_mm_s(7200.0) == pytest.approx(0.6992, abs=1e-4)       # the peak, at w = 30 deg


def test_eqs_1_to_4_vertex_direction_and_hour_angle_against_erfa():
    import math

    import erfa
    lat = math.radians(25.65)                    # FAST, Guizhou
    for dec_deg, ha_deg in ((10, -40), (45, 30), (-20, 170), (60, -120), (25.65, 0.5)):
        dec, ha = math.radians(dec_deg), math.radians(ha_deg)
        theta, beta = fn.vertex_direction(dec, ha, lat)
        az, el = erfa.hd2ae(ha, dec, lat)
        assert theta == pytest.approx(math.pi / 2 - el, abs=1e-12)
        assert math.cos(beta - az) == pytest.approx(1.0, abs=1e-12)        # azimuth N through E
    # eq (2) with S_0 the sidereal time at 0 h UT: within 0.05 s of ERFA's for a Beijing evening
    d1, d2 = erfa.cal2jd(2026, 12, 16)
    s0_h = math.degrees(erfa.gmst06(d1, d2, d1, d2)) / 15
    t_bj = 21.5                                  # 21:30 Beijing time = 13:30 UT
    lon_h, ra_h = 106.856 / 15, 5.0
    ut_frac = (t_bj - 8) / 24
    lst_h = math.degrees(erfa.gmst06(d1, d2 + ut_frac, d1, d2 + ut_frac)) / 15 + lon_h
    want = (lst_h - ra_h) % 24
    assert abs(((fn.hour_angle_h(s0_h, t_bj, lon_h, ra_h) - want) + 12) % 24 - 12) * 3600 < 0.05


def test_table1_consistent_rows_within_three_counts(result):
    for k, row in enumerate(result["table1"]):
        p = row["paper"]
        assert row["periods"] == p["k0"] + p["k1"] + p["kn"] or row["flagged"], k
        if row["flagged"]:
            continue
        for key in ("break_n", "k0", "k1", "kn"):
            assert abs(row[key] - p[key]) <= 3, (k, key, row[key], p[key])
    # the flagged T = 2 s / 1.6 mm/s row: our break_n is the paper's own k_n
    r = result["table1"][3]
    assert r["break_n"] == r["paper"]["kn"] == 1485


@pytest.mark.parametrize("table", ["table3", "table4"])
def test_tables_3_and_4_within_two_percent(result, table):
    for row in result[table]:
        if len(row["levels_mm_s"]) == 1:
            continue                                   # the Table 1 rows repeated
        p = row["paper"]
        for key in ("break_n", "k0", "k1", "kn", "rms_mm"):
            assert abs(row[key] / p[key] - 1) <= 0.02, (row["levels_mm_s"], row["overshoot"], key)


def test_the_optimal_planner_beats_the_papers_best(result):
    r = result["optimal"]
    assert r["periods"] == 7197 and r["violations"] == 0
    assert r["max_period_end_error_mm"] <= 0.7
    assert r["break_n"] < 0.7 * 574                    # the paper's best, 574, by more than 30 %
    assert r["rms_mm"] < 0.3347


def test_cli_json_and_table_choice(capsys):
    assert main(["fast-nodes", "--table", "3", "--horizon", "0", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert "table3" in r and "table1" not in r and "optimal" not in r
    assert main(["fast-nodes", "--grid", "0.5"]) == 2
    assert "finer than half" in capsys.readouterr().err
