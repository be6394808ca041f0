"""What a study seed means: every Monte-Carlo flight on its own stream of
``SeedSequence(seed).spawn(n)``, so studies with neighbouring seeds share no flight; the
leaderboard's Monte-Carlo suite is the same study's first flights (one definition)."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from cli_run import run_lucontrol

import lucontrol_env  # noqa: F401  (registers the ids)
from baselines.lu import make_controller
from benchmarks.monte_carlo import batched_monte_carlo
from lucontrol_env.envs.vector_env import make_vector_env
from lucontrol_env.tasks.scenarios import study_flight_seeds
from lucontrol_env.tasks.suites import monte_carlo


def _initial_states(seeds: list[int]) -> np.ndarray:
    """The states the paper-randomised vector env starts from with one seed per environment."""
    venv = make_vector_env(len(seeds), env_id="LuClimb-v0", randomisation="paper")
    venv.reset(seed=seeds)
    return np.array(venv.state, copy=True)


def test_flight_seeds_are_the_spawned_children_and_do_not_depend_on_the_study_size() -> None:
    children = np.random.SeedSequence(7).spawn(50)
    expected = [int(c.generate_state(1, np.uint64)[0]) for c in children]
    assert study_flight_seeds(7, 50) == expected
    assert study_flight_seeds(7, 20, first=30) == expected[30:]
    assert len(set(study_flight_seeds(0, 1000)) | set(study_flight_seeds(1, 1000))) == 2000
    with pytest.raises(ValueError, match="study seed must be a non-negative integer; got -1"):
        study_flight_seeds(-1, 3)


def test_montecarlo_seeds_0_and_1_share_no_flight(tmp_path: Path) -> None:
    runs = {}
    for seed in (0, 1):
        out = tmp_path / f"seed{seed}"
        p = run_lucontrol("montecarlo", "--n", "2000", "--seed", str(seed), "--out", str(out))
        assert p.returncode == 0, p.stderr
        assert f"seed {seed})" in p.stdout  # the study seed is printed with the results
        runs[seed] = json.loads((out / "monte_carlo.json").read_text())
    a, b = runs[0], runs[1]
    assert a["seed"] == 0 and b["seed"] == 1
    stats = ("E_bar_mean_ft", "E_bar_p95_ft", "E_bar_worst_ft", "failure_rate")
    assert {k: a[k] for k in stats} != {k: b[k] for k in stats}
    states_a = _initial_states(a["flights"]["seed"])
    states_b = _initial_states(b["flights"]["seed"])
    assert len({row.tobytes() for row in states_a}) == 2000  # no flight twice within a study
    shared = {row.tobytes() for row in states_a} & {row.tobytes() for row in states_b}
    assert not shared, f"{len(shared)} flights in both studies"
    # the recorded seeds are the flights flown: flight 5 of study 1 flown alone gives its numbers
    env = gym.make("LuClimb-v0", randomisation="paper")
    obs, _ = env.reset(seed=b["flights"]["seed"][5])
    policy = make_controller("lu3", "LuClimb-v0", env.unwrapped)
    done, info = False, {}
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    assert info["episode_metrics"]["E_bar_ft"] == b["flights"]["E_bar_ft"][5]


def test_leaderboard_monte_carlo_suite_is_the_studys_first_flights() -> None:
    n, seed = 12, 4
    cases = monte_carlo(n, seed)
    venv = make_vector_env(n, env_id="LuClimb-v0", randomisation="paper")
    _, infos = venv.reset(seed=study_flight_seeds(seed, n))
    for i, case in enumerate(cases):
        pert = {k: float(v[i]) for k, v in infos["perturbation"].items() if not k.startswith("_")}
        assert case.perturbation == pert
        assert case.wind == ("paper" if infos["wind"][i] == "paper" else None)
        assert case.aero_scale == float(infos["aero_scale"][i][0])
    assert max(c.perturbation["altitude_ft"] for c in monte_carlo(200, 0)) > 200.0  # h0 to 1,000
    assert monte_carlo(5, seed) == cases[:5]
    study = batched_monte_carlo(n, "lu3", seed, per_flight=True)
    assert study["flights"]["seed"] == study_flight_seeds(seed, n)
