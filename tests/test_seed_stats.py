"""Seed statistics of the leaderboard (rliable IQM, stratified-bootstrap intervals, profiles) and the
crash-penalised E_bar that keeps a crashed flight from looking good."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.leaderboard.seed_stats import algorithm_runs, penalised_e_bar, seed_statistics


def _case(e_bar, e_max, outcome="finished", flown=100.0, duration=100.0):
    return {"case": "c", "E_bar_ft": e_bar, "E_max_ft": e_max, "outcome": outcome,
            "time_flown_s": flown, "duration_s": duration}  # fmt: skip


def test_a_crash_is_charged_its_worst_error_for_the_rest_of_the_reference():
    assert penalised_e_bar(_case(5.0, 40.0)) == 5.0
    crashed = _case(2.0, 300.0, outcome="crash: altitude below the ground", flown=10.0)
    assert penalised_e_bar(crashed) == pytest.approx((2.0 * 10.0 + 300.0 * 90.0) / 100.0)
    # a flight that crashed early never beats holding its worst error to the end
    assert penalised_e_bar(crashed) > crashed["E_bar_ft"]


def _result(per_entry):
    entries = []
    for name, group, cases in per_entry:
        entries.append({"name": name, "group": group,
                        "suites": {"table1": {"status": "ok", "n_failed": 0, "cases": cases}}})  # fmt: skip
    return {"entries": entries, "config": {"suites": ["table1"]}}


def test_iqm_and_interval_over_seeds_with_rliable():
    pytest.importorskip("rliable")
    rng = np.random.default_rng(0)
    good = [[_case(float(x), 2 * float(x)) for x in rng.uniform(1, 2, 9)] for _ in range(3)]
    bad = [_case(1.0, 500.0, outcome="crash", flown=5.0) for _ in range(9)]
    result = _result([(f"ppo-x-s{i}", "ppo-x", good[i]) for i in range(3)] + [("lu3", None, bad)])
    assert algorithm_runs(result) == {"ppo-x": ["ppo-x-s0", "ppo-x-s1", "ppo-x-s2"], "lu3": ["lu3"]}
    stats = seed_statistics(result)["suites"]["table1"]
    x = stats["ppo-x"]
    assert x["runs"] == 3 and x["flights"] == 9
    assert x["ci_low_ft"] <= x["iqm_ft"] <= x["ci_high_ft"]
    assert 1.0 <= x["iqm_ft"] <= 2.0
    # every flight of lu3 crashed at 5 s with a 500 ft error: its E_bar* is near 500, not 1
    assert stats["lu3"]["iqm_ft"] == pytest.approx((1.0 * 5 + 500.0 * 95) / 100)


def test_an_algorithms_interval_does_not_depend_on_the_others_scored_beside_it():
    pytest.importorskip("rliable")
    rng = np.random.default_rng(1)
    groups = {name: [[_case(float(x), 2 * float(x)) for x in rng.uniform(1, 9, 8)] for _ in range(3)]
              for name in ("ppo-a", "ppo-b", "ppo-c")}  # fmt: skip

    def intervals(names):
        result = _result([(f"{n}-s{i}", n, groups[n][i]) for n in names for i in range(3)])
        return seed_statistics(result)["suites"]["table1"]

    alone = intervals(["ppo-c"])["ppo-c"]
    beside = intervals(["ppo-a", "ppo-b", "ppo-c"])["ppo-c"]
    first = intervals(["ppo-c", "ppo-a"])["ppo-c"]
    assert alone == beside == first
    assert alone["ci_low_ft"] < alone["ci_high_ft"]
