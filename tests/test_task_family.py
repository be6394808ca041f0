"""The point-to-point task family: a new generator task at every reset, never a suite task."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401
from lucontrol_env.envs.task_family import PointToPointFamily, make_point_to_point_family
from lucontrol_env.tasks.point_to_point import TASK_LIMITS
from lucontrol_env.tasks.point_to_point_suite import draw_task, point_to_point_tasks


def test_a_seeded_reset_draws_the_same_task_and_start_and_seeds_differ():
    env = make_point_to_point_family(control_dt_s=0.5)
    obs_a, info_a = env.reset(seed=7)
    obs_b, info_b = env.reset(seed=8)
    obs_c, info_c = env.reset(seed=7)
    assert info_a["task"] == info_c["task"] != info_b["task"]
    np.testing.assert_array_equal(obs_a, obs_c)
    # The env flies the task drawn: its reference starts and ends where the task says.
    ref = env.unwrapped.reference
    assert ref.duration_s == info_c["task"]["duration_s"]
    assert set(info_c["task"]) == set(TASK_LIMITS)


def test_unseeded_resets_walk_the_stream_and_never_draw_a_suite_task():
    suite = [t["env_args"] for t in point_to_point_tasks()]
    env = make_point_to_point_family(control_dt_s=0.5)
    env.reset(seed=0)
    tasks = [env.reset()[1]["task"] for _ in range(12)]
    assert len({tuple(sorted(t.items())) for t in tasks}) == len(tasks)
    assert not any(t in suite for t in tasks)
    # Excluding a task is honoured: the family with the first draw excluded draws another.
    first = make_point_to_point_family(control_dt_s=0.5).reset(seed=3)[1]["task"]
    fam = PointToPointFamily(gym.make("LuPointToPoint-v0", control_dt_s=0.5), exclude=[first])
    assert fam.reset(seed=3)[1]["task"] != first


def test_an_episode_of_the_family_runs_to_its_end_and_the_next_is_a_new_task():
    env = make_point_to_point_family("LuPointToPointIncremental-v0", control_dt_s=0.5)
    _, first = env.reset(seed=1)
    steps, done = 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        steps += 1
        done = terminated or truncated
    if truncated:
        assert steps == int(np.ceil(env.unwrapped.reference.duration_s / 0.5 - 1e-9))
    assert "episode_metrics" in info
    # The next reset flies the stream's next task; a reset with the same seed the same task.
    assert env.reset()[1]["task"] != first["task"]
    assert env.reset(seed=1)[1]["task"] == first["task"]


def test_kinds_are_honoured_and_bad_input_is_refused():
    env = make_point_to_point_family(kinds=("climb",), control_dt_s=0.5)
    for seed in range(4):
        task = env.reset(seed=seed)[1]["task"]
        assert task["hf_ft"] > task["h0_ft"] and task["machf"] == task["mach0"]
    with pytest.raises(ValueError, match="kinds must be some of"):
        make_point_to_point_family(kinds=("loop",))
    with pytest.raises(ValueError, match="wraps a LuPointToPoint-v0 env"):
        PointToPointFamily(gym.make("LuChallenge1-v0"))
    with pytest.raises(ValueError, match="unknown task kind"):
        draw_task(np.random.default_rng(0), "loop")
