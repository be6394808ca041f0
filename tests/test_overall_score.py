"""The leaderboard's overall score: oracle ratios that count Mach and failures, and its order."""

from __future__ import annotations

import pytest

from benchmarks.leaderboard.overall_score import (
    Q_FAIL,
    flight_ratio,
    overall_order,
    overall_scores,
    trained_for,
)

BOUND = {"E_max_ft": 80.0, "max_mach_error": 0.01}


def _case(name: str, e_max: float, mach: float, outcome: str = "finished") -> dict:
    return {"case": name, "E_max_ft": e_max, "max_mach_error": mach, "outcome": outcome}


def test_an_entry_that_drops_mach_is_charged_for_it_even_below_the_altitude_bound():
    assert flight_ratio(_case("t", 40.0, 0.005), BOUND) == pytest.approx(0.5)
    # half the oracle's altitude error, but five times the Mach error it allows
    assert flight_ratio(_case("t", 40.0, 0.05), BOUND) == pytest.approx(5.0)
    # the Mach floor is the Challenge's limit: a 0.008 error against an oracle's 0.001 is fine
    assert flight_ratio(_case("t", 80.0, 0.008), {"E_max_ft": 80.0, "max_mach_error": 0.001}) == 1.0


def test_a_failed_flight_scores_worse_than_any_finished_one():
    crashed = flight_ratio(_case("t", 1.0, 0.0, "crash: altitude below the ground"), BOUND)
    assert crashed == Q_FAIL
    assert flight_ratio(_case("t", 1e6, 0.0), BOUND) == Q_FAIL  # capped, never above a failure


def _result(entries: list[dict]) -> dict:
    return {"config": {"suites": ["table1", "challenge"]}, "entries": entries}


def _entry(name: str, cases: list[dict] | None, kind: str = "scripted", **kw) -> dict:
    challenge = (
        {"status": "ok", "n_failed": sum(c["outcome"] != "finished" for c in cases), "cases": cases}
        if cases is not None
        else {"status": "n/a", "reason": "cannot fly it"}
    )
    table1 = {"status": "ok", "n_failed": 0, "cases": []}
    return {"name": name, "kind": kind, "suites": {"table1": table1, "challenge": challenge}, **kw}


def test_overall_scores_order_and_marks():
    bounds = {"task 1": {"oracle": BOUND}, "task 2": {"oracle": BOUND}}
    entries = [
        _entry("good", [_case("task 1", 80.0, 0.0), _case("task 2", 160.0, 0.0)]),
        _entry("drops-mach", [_case("task 1", 40.0, 0.2), _case("task 2", 40.0, 0.2)]),
        _entry("cannot", None),
        _entry(
            "climber",
            [_case("task 1", 400.0, 0.0), _case("task 2", 400.0, 0.0)],
            kind="learned",
            trained_on="LuClimb-v0",
        ),  # fmt: skip
    ]
    scores = overall_scores(_result(entries), bounds, ("challenge", "point_to_point"))
    assert scores["good"]["overall"] == pytest.approx(2.0**0.5)  # gmean(1, 2)
    assert scores["drops-mach"]["overall"] == pytest.approx(20.0)
    assert scores["cannot"]["overall"] is None
    assert scores["climber"]["not_trained_for"] == ["challenge"]
    order = overall_order(scores, {"good": 2.0, "drops-mach": 1.0, "cannot": 1.5, "climber": 1.0})
    assert order == ["good", "climber", "drops-mach", "cannot"]


def test_trained_for_reads_the_training_env_ids():
    agent = {"kind": "learned", "trained_on": ["LuChallenge1-v0"]}
    assert trained_for(agent, "challenge") is True
    assert trained_for(agent, "table1") is False
    assert trained_for({"kind": "scripted"}, "challenge") is None
