"""Point-to-point agents against the oracle: the per-task tests, the median seed, the CLI report."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.learning_curves import suite_lines
from benchmarks.point_to_point_agents import group_summary, judge_flight, run_summary
from lucontrol_env.tasks.point_to_point_suite import BOUNDS_FILE
from tests.cli_run import run_lucontrol

ORACLE = {"E_max_ft": 100.0, "max_mach_error": 0.005, "challenge_limits_attainable": False}


def _case(e_max: float, mach: float, outcome: str = "finished", e_bar: float = 10.0) -> dict:
    return {
        "case": "t", "E_max_ft": e_max, "E_bar_ft": e_bar, "max_mach_error": mach,
        "within_challenge_limits": e_max <= 50.0 and mach <= 0.01, "outcome": outcome,
        "time_flown_s": 60.0 if outcome == "finished" else 30.0, "duration_s": 60.0,
    }  # fmt: skip


def test_close_is_within_twice_the_oracle_or_the_floors():
    assert judge_flight(_case(200.0, 0.02), ORACLE)["close"]  # 2 x 100 ft, the 0.02 floor
    assert not judge_flight(_case(201.0, 0.0), ORACLE)["close"]
    assert not judge_flight(_case(10.0, 0.021), ORACLE)["close"]
    small = {**ORACLE, "E_max_ft": 1.0}
    assert judge_flight(_case(50.0, 0.0), small)["close"]  # the 50 ft floor
    assert not judge_flight(_case(51.0, 0.0), small)["close"]
    crashed = judge_flight(_case(10.0, 0.0, outcome="crash: altitude below the ground"), ORACLE)
    assert not crashed["close"] and crashed["q"] == 100.0
    # a failed flight's E_bar* charges its E_max over the time it did not fly
    assert crashed["E_bar_star_ft"] == pytest.approx((10.0 * 30.0 + 10.0 * 30.0) / 60.0)


def test_within_the_limits_counts_only_where_the_oracle_attains_them():
    attainable = {**ORACLE, "challenge_limits_attainable": True}
    assert judge_flight(_case(40.0, 0.005), attainable)["within_limits"]
    assert not judge_flight(_case(40.0, 0.005), ORACLE)["within_limits"]
    assert not judge_flight(_case(60.0, 0.005), attainable)["within_limits"]


def test_the_median_seed_is_the_median_suite_score():
    def flights(ratio: float) -> list[dict]:
        return [judge_flight(_case(100.0 * ratio, 0.0, e_bar=ratio), ORACLE) for _ in range(4)]

    runs = {"a": flights(3.0), "b": flights(1.0), "c": flights(9.0)}
    g = group_summary(runs)
    assert g["median_seed"] == "a"
    assert run_summary(runs["a"])["suite_score"] == pytest.approx(3.0)
    lo, hi = g["E_bar_star_ci_ft"]
    assert lo <= g["E_bar_star_iqm_ft"] <= hi


def test_the_report_flies_a_suite_to_its_end_and_reads_back(tmp_path: Path):
    doc = json.loads(BOUNDS_FILE.read_text())
    doc["tasks"] = [t for t in doc["tasks"] if t["name"] == "p2p-06-descent"]
    bounds = tmp_path / "bounds.json"
    bounds.write_text(json.dumps(doc))
    out = tmp_path / "report"
    r = run_lucontrol(
        "report", "point-to-point-agents", "lu2", "--scripted", "--bounds", str(bounds),
        "--out", str(out),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    result = json.loads((out / "point_to_point_agents.json").read_text())
    (suite,) = result["suites"]
    flight = suite["runs"]["lu2"]["flights"][0]
    assert flight["case"] == "p2p-06-descent" and flight["outcome"] == "finished"
    assert flight["close"] == (flight["E_max_ft"] <= max(2 * 45.432, 50.0) and
                               flight["max_mach_error"] <= 0.02)  # fmt: skip
    assert suite["groups"]["lu2"]["median_seed"] == "lu2"
    assert "| `lu2` |" in (out / "point_to_point_agents.md").read_text()
    assert (out / "point_to_point_agents.png").stat().st_size > 1000
    assert "suite seed 2026 lu2: median seed lu2" in r.stdout


def test_the_report_refuses_a_bounds_file_without_point_to_point_tasks(tmp_path: Path):
    doc = json.loads(BOUNDS_FILE.read_text())
    doc["tasks"] = [t for t in doc["tasks"] if t["kind"] == "challenge"]
    bounds = tmp_path / "bounds.json"
    bounds.write_text(json.dumps(doc))
    r = run_lucontrol("report", "point-to-point-agents", "lu2", "--scripted", "--bounds",
                      str(bounds), "--out", str(tmp_path / "x"))  # fmt: skip
    assert r.returncode != 0
    assert "holds no bounded point-to-point task" in r.stderr
    assert not (tmp_path / "x").exists()


def test_the_family_learning_curve_lines_are_suite_iqms():
    doc = json.loads(BOUNDS_FILE.read_text())
    oracle_e_max = [t["oracle"]["E_max_ft"] for t in doc["tasks"] if t["kind"] != "challenge"]
    oracle, best = suite_lines()
    assert oracle is not None and best is not None
    assert min(oracle_e_max) < oracle["E_max_ft"] < max(oracle_e_max)
    assert best["name"] != "nmpc"  # observation-only: NMPC reads the reference ahead
    assert best["E_max_ft"] > oracle["E_max_ft"]
