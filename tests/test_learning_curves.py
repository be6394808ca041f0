"""The learning-curve report: one curve per algorithm and task, named by the runs' algorithm."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from benchmarks.learning_curves import run_info, summarise  # noqa: E402


def test_a_shipped_group_is_one_curve_labelled_by_its_algorithm():
    tasks = summarise(["ppo-challenge1"], fly_final=False)
    task = tasks["LuChallenge1-v0"]
    assert task["label"] == "PPO"
    assert task["seeds"] == [0, 1, 2, 3, 4]
    assert task["n_runs"] == 5 and len(task["curve"]["iqm"]) == len(task["curve"]["timesteps"])
    assert task["oracle"]["E_max_ft"] == pytest.approx(79.6, abs=0.1)


def test_runs_of_two_algorithms_on_one_task_are_refused(tmp_path: Path):
    run = tmp_path / "LuChallenge1-v0__sac__0__1"
    run.mkdir()
    (run / "config.json").write_text(json.dumps({"algo": "sac", "env_id": "LuChallenge1-v0"}))
    assert run_info(run)["algo"] == "sac"
    with pytest.raises(ValueError, match="report each algorithm on its own"):
        summarise(["ppo-challenge1-s0", str(run)], fly_final=False)


def test_each_case_is_set_against_its_own_start_bound(tmp_path: Path):
    from benchmarks.learning_curves import case_bounds, start_bounds
    from lucontrol_env.model.airframe import load_airframe

    task = {"env_id": "LuChallenge1-v0", "start": "+200 ft h0",
            "oracle": {"E_max_ft": 201.5, "max_mach_error": 0.01}}  # fmt: skip
    doc = {"tables_sha256": load_airframe().tables_sha256, "tasks": [task]}
    path = tmp_path / "start_bounds.json"
    path.write_text(json.dumps(doc))
    starts = start_bounds("LuChallenge1-v0", path)
    assert starts == {"+200 ft h0": {"E_max_ft": 201.5, "max_mach_error": 0.01}}
    assert start_bounds("LuChallenge2-v0", path) == {}
    bounds = case_bounds("LuChallenge1-v0", {"E_max_ft": 79.6}, starts)
    assert bounds["+200 ft h0"] == 201.5  # the start's own
    assert bounds["-5 deg theta0"] is None  # not computed: no bound, not the nominal one
    assert bounds["nominal"] == bounds["aero -30 %"] == bounds["wind (Eq. 32)"] == 79.6
    path.write_text(json.dumps(doc | {"tables_sha256": "other tables"}))
    assert start_bounds("LuChallenge1-v0", path) == {}  # bounds of other tables are not used
