"""The optimal-control oracle: a tiny task whose answer can be checked, and its command's input checks."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401
from tests.cli_run import run_lucontrol

pytest.importorskip("casadi")

#: A 3 s, 100 ft climb with tau_h = 1 s at 20,000 ft, Mach 0.8: short enough to solve in seconds.
TINY = dict(h0_ft=20000.0, mach0=0.8, hf_ft=20100.0, machf=0.8, tau_h_s=1.0, duration_s=3.0)


@pytest.fixture(scope="module")
def tiny_oracle():
    from lucontrol_env.trajopt.oracle import OracleSettings
    from lucontrol_env.trajopt.oracle_replay import run_oracle

    return run_oracle("LuPointToPoint-v0", dict(TINY), OracleSettings(n_intervals=24), None)


def test_tiny_oracle_converges_and_its_replay_agrees(tiny_oracle):
    r = tiny_oracle
    assert r["optimiser"]["success"], r["optimiser"]["stages"]
    assert r["finished"]
    # The env's own flight of the optimal controls is the optimiser's flight to within a few ft.
    assert abs(r["E_max_ft"] - r["optimiser"]["E_max_ft"]) < 3.0
    assert r["replay"]["largest_altitude_difference_from_optimiser_ft"] < 3.0
    # The Mach limit holds on the optimiser's path (and, to replay accuracy, in the env).
    assert r["optimiser"]["max_mach_error"] <= 0.01 + 1e-4
    assert r["max_mach_error"] <= 0.012
    # 100 ft at tau 1 s asks 100 ft/s of climb rate at once: the bound is set early and is > 0.
    assert r["optimiser"]["E_max_ft"] > 1.0
    assert r["bound_set"]["replay"]["time_of_largest_error_s"] < 1.5


@pytest.mark.parametrize("policy", ["trim-hold", "lu1", "lu3"])
def test_tiny_oracle_is_never_worse_than_a_feasible_controller(tiny_oracle, policy):
    from baselines.registry import make_policy
    from lucontrol_env.envs.rollout import fly

    env = gym.make("LuPointToPoint-v0", **TINY)
    record = fly(env, make_policy(policy, "LuPointToPoint-v0", env))
    m = record.metrics
    if m["max_mach_error"] <= 0.01:  # the controller's flight is feasible for the oracle's problem
        assert tiny_oracle["optimiser"]["E_max_ft"] <= m["E_max_ft"] + 0.5
        assert tiny_oracle["E_max_ft"] <= m["E_max_ft"] + 3.0


def test_oracle_mesh_is_graded_and_covers_the_task():
    from lucontrol_env.trajopt.oracle import OracleSettings

    mesh = OracleSettings(n_intervals=100, grading=2.5).mesh(60.0)
    assert mesh[0] == 0.0 and np.isclose(mesh[-1], 60.0)
    steps = np.diff(mesh)
    assert np.all(steps > 0.0) and steps[0] < steps[-1] / 5.0


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["LuNope-v0"], "unknown env"),
        (["LuChallenge1-v0", "--intervals", "2"], "--intervals"),
        (["LuChallenge1-v0", "--env-arg", "wind=1"], "nominal model"),
        (["LuPointToPoint-v0", "--env-arg", "h0_ft=-5"], "h0_ft"),
    ],
)
def test_oracle_bad_input_is_one_line_and_exit_2(args, needle):
    out = run_lucontrol("oracle", *args, "--json")
    assert out.returncode == 2, out.stderr
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], out.stderr


def test_an_altitude_offset_start_costs_the_oracle_its_offset():
    """A start 60 ft above the tiny task's reference: no flight can have a smaller largest error
    than the 60 ft it starts with, and the start's bound is what its replay flies."""
    from lucontrol_env.trajopt.oracle import OracleSettings
    from lucontrol_env.trajopt.oracle_replay import run_oracle

    kwargs = dict(TINY) | {"perturbation": {"altitude_ft": 60.0}}
    r = run_oracle("LuPointToPoint-v0", kwargs, OracleSettings(n_intervals=24), None)
    assert r["optimiser"]["success"], r["optimiser"]["stages"]
    assert r["perturbation"] == {"altitude_ft": 60.0}
    assert r["E_max_ft"] >= 60.0 - 1e-6
    assert r["optimiser"]["E_max_ft"] >= 60.0 - 1e-6
    assert r["E_max_ft"] < 120.0  # the climb is flown, not just the offset kept


def test_table1_start_bounds_cover_each_challenge_task_from_each_start():
    from benchmarks.oracle_bounds import bounds_command, start_task_list
    from lucontrol_env.tasks.suites import SUITES

    tasks = start_task_list()
    assert len(tasks) == 3 * len(SUITES["table1"]) == 27
    assert {t["env_id"] for t in tasks} == {f"LuChallenge{k}-v0" for k in (1, 2, 3)}
    table1 = {c.name: dict(c.perturbation) for c in SUITES["table1"]}
    for t in tasks:
        assert t["perturbation"] == table1[t["start"]] and t["env_args"] == {}
    assert "--table1-starts" in bounds_command(20, 2026, 80, 24, starts=True)


def test_table1_starts_refuse_the_shipped_file_and_the_point_to_point_flag():
    for extra in (["--no-challenge", "--out", "x.json"], ["--update-shipped-bounds"]):
        p = run_lucontrol("report", "oracle-bounds", "--table1-starts", *extra)
        assert p.returncode == 2 and "--table1-starts" in p.stderr, p.stderr
