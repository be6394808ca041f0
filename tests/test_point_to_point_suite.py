"""The seeded point-to-point suite, its stored oracle bounds, Lu III on flight path, and the oracle
ratios of the leaderboard."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import lucontrol_env  # noqa: F401
from lucontrol_env.tasks.point_to_point_suite import (
    ALTITUDE_RANGE_FT,
    KINDS,
    MACH_RANGE,
    point_to_point_cases,
    point_to_point_tasks,
)


def test_suite_is_deterministic_and_covers_every_kind():
    a, b = point_to_point_tasks(5, seed=3), point_to_point_tasks(5, seed=3)
    assert a == b
    assert a[:1] != point_to_point_tasks(1, seed=4)
    assert {t["kind"] for t in a} == set(KINDS)
    for t in a:
        args = t["env_args"]
        for key in ("h0_ft", "hf_ft"):
            assert ALTITUDE_RANGE_FT[0] <= args[key] <= ALTITUDE_RANGE_FT[1]
        for key in ("mach0", "machf"):
            assert MACH_RANGE[0] <= args[key] <= MACH_RANGE[1]
        if t["kind"] == "climb":
            assert 200.0 <= args["hf_ft"] - args["h0_ft"] <= 3000.0
        if t["kind"] == "decelerate":
            assert args["machf"] < args["mach0"] and args["hf_ft"] == args["h0_ft"]
    # Every task is a flyable env.
    env = gym.make("LuPointToPoint-v0", **a[0]["env_args"])
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(obs))


def test_cases_carry_their_task_arguments():
    cases = point_to_point_cases(3, seed=0)
    assert all(c.env_id == "LuPointToPoint-v0" and c.env_args for c in cases)
    assert cases[0].env_kwargs()["h0_ft"] == cases[0].env_args["h0_ft"]


def test_stored_bounds_belong_to_this_suite_and_these_tables():
    from lucontrol_env.model.airframe import load_airframe
    from lucontrol_env.tasks.point_to_point_suite import load_bounds

    doc = load_bounds()
    assert doc["tables_sha256"] == load_airframe().tables_sha256, (
        "oracle bounds are stale: lucontrol report oracle-bounds --update-shipped-bounds"
    )
    gen = doc["generator"]
    suite = {t["name"]: t for t in point_to_point_tasks(gen["n"], gen["seed"])}
    stored = [t for t in doc["tasks"] if t["name"] in suite]
    others = [t["name"] for t in doc["tasks"] if t["name"] not in suite]
    assert set(others) <= {"task 1", "task 2", "task 3"}
    assert stored and (not doc["complete"] or len(stored) == gen["n"])
    for t in stored:
        assert t["env_args"] == suite[t["name"]]["env_args"]
        o = t["oracle"]
        assert o["command"].startswith("lucontrol oracle LuPointToPoint-v0")
        assert o["E_max_ft"] >= 0.0 and o["E_bar_ft"] <= o["E_max_ft"] + 1e-9


def test_oracle_ratios_count_limits_and_failures():
    from benchmarks.leaderboard.oracle_scores import entry_ratios

    bounds = {
        "a": {"oracle": {"E_max_ft": 10.0, "E_bar_ft": 2.0, "challenge_limits_attainable": True}},
        "b": {"oracle": {"E_max_ft": 100.0, "E_bar_ft": 5.0, "challenge_limits_attainable": False}},
        "c": {"oracle": {"E_max_ft": 20.0, "E_bar_ft": 1.0, "challenge_limits_attainable": True}},
    }
    cases = [
        {"case": "a", "E_max_ft": 40.0, "E_bar_ft": 8.0, "within_challenge_limits": True,
         "outcome": "finished"},
        {"case": "b", "E_max_ft": 140.0, "E_bar_ft": 5.0, "within_challenge_limits": False,
         "outcome": "finished"},
        {"case": "c", "E_max_ft": 0.0, "E_bar_ft": 0.0, "within_challenge_limits": False,
         "outcome": "crash: altitude below the ground"},
    ]  # fmt: skip
    r = entry_ratios(cases, bounds)
    assert np.isclose(r["E_max_ratio_gmean"], np.sqrt(4.0 * 1.4))
    assert np.isclose(r["E_max_ratio_worst"], 4.0)
    assert r["within_limits_where_attainable"] == "1/1"
    assert r["within_1.5x_oracle_elsewhere"] == "1/1"
    assert r["n_failed"] == 1


def test_lu3_gamma_climbs_where_lu3_does_not():
    from baselines.registry import make_policy
    from lucontrol_env.envs.rollout import fly

    task = dict(h0_ft=20000.0, mach0=0.8, hf_ft=20200.0, machf=0.8, tau_h_s=5.0, duration_s=20.0)
    out = {}
    for name in ("lu3", "lu3-gamma"):
        env = gym.make("LuPointToPoint-v0", **task)
        out[name] = fly(env, make_policy(name, "LuPointToPoint-v0", env)).metrics
    assert out["lu3-gamma"]["finished"]
    assert out["lu3-gamma"]["E_max_ft"] < 0.5 * out["lu3"]["E_max_ft"]
