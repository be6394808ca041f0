"""The batched Monte-Carlo study (benchmarks/monte_carlo.py): the same numbers every run and for
any thread count, a clear error on bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numba
import pytest
from cli_run import run_lucontrol

from benchmarks.monte_carlo import batched_monte_carlo


def test_same_seed_same_statistics_and_any_thread_count() -> None:
    a = batched_monte_carlo(24, "lu3", seed=5)
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        b = batched_monte_carlo(24, "lu3", seed=5)
    finally:
        numba.set_num_threads(before)
    keys = ("E_bar_mean_ft", "E_bar_p95_ft", "E_bar_worst_ft", "E_max_worst_ft", "failure_rate")
    assert {k: a[k] for k in keys} == {k: b[k] for k in keys}
    assert a["n_flights"] == 24 and 0.0 <= a["failure_rate"] <= 1.0
    assert math.isfinite(a["E_bar_mean_ft"]) and a["E_bar_mean_ft"] > 0.0
    # Every flight ends once, at the reference's last sample: the climb's whole length in steps.
    climb = gym.make("LuClimb-v0").unwrapped
    assert a["steps"] == climb.max_episode_steps == round(climb.reference.duration_s / 0.02)


def test_other_seed_other_flights() -> None:
    assert (
        batched_monte_carlo(8, seed=1)["E_bar_mean_ft"]
        != batched_monte_carlo(8, seed=2)["E_bar_mean_ft"]
    )


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n": 0}, "n must be a positive integer"),
        ({"n": 2.5}, "n must be a positive integer"),
        ({"n": True}, "n must be a positive integer"),
        ({"n": 4, "policy": "ppo"}, "policy must be one of lu1, lu2, lu3, lu3-qp"),
    ],
)
def test_bad_input_is_a_clear_error(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        batched_monte_carlo(**kwargs)


def test_cli_writes_every_flight_and_a_histogram(tmp_path: Path) -> None:
    p = run_lucontrol("montecarlo", "--n", "8", "--seed", "3", "--out", str(tmp_path), "--json")
    assert p.returncode == 0, p.stderr
    summary = json.loads(p.stdout)
    full = json.loads((tmp_path / "monte_carlo.json").read_text())
    assert summary["n_flights"] == 8 and len(full["flights"]["E_bar_ft"]) == 8
    assert summary["E_bar_mean_ft"] == batched_monte_carlo(8, seed=3)["E_bar_mean_ft"]
    assert (tmp_path / "monte_carlo.png").read_bytes().startswith(b"\x89PNG")


@pytest.mark.parametrize("args", [("--n", "0"), ("--n", "many"), ("--policy", "ppo")])
def test_cli_bad_arguments_exit_2_with_one_line(args: tuple[str, ...]) -> None:
    p = run_lucontrol("montecarlo", *args)
    assert p.returncode == 2
    assert "montecarlo" in p.stderr and "Traceback" not in p.stderr


def test_nmpc_flies_the_study_at_its_own_control_interval_as_the_leaderboard_does() -> None:
    from baselines.nmpc import CONTROL_DT_S
    from benchmarks.leaderboard.flights import fly_cases
    from lucontrol_env.tasks.suites import monte_carlo

    r = batched_monte_carlo(1, "nmpc", seed=0, per_flight=True)
    assert r["control_dt_s"] == CONTROL_DT_S == 0.1
    assert r["steps"] == math.ceil(65.86 / CONTROL_DT_S - 1e-9)
    # The same flight as the leaderboard's first Monte-Carlo case, flown one at a time.
    dt_s, (flight,) = fly_cases("nmpc", "LuClimb-v0", monte_carlo(1))
    assert dt_s == CONTROL_DT_S
    assert r["flights"]["E_max_ft"][0] == pytest.approx(flight.metrics["E_max_ft"], rel=1e-9)
