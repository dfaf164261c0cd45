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
    c = m["table2_counts"]
    assert c[0] == 1987 and abs(c[1] - 3170) <= 2 and abs(c[2] - 962) <= 3 and c[3] == 303
    assert c[4] == 278 and c[6] == 241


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
