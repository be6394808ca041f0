"""Same seed, same flight, to the bit: across reset/step sequences, copies, pickling, and the worker
processes of Gymnasium's ``AsyncVectorEnv`` and Stable-Baselines3's ``SubprocVecEnv``.

Most tests fly ``LuChallenge1-v0`` with a coarse control interval (0.5 s, 120 steps an episode)
and the paper's domain randomisation, so that the seed decides the initial perturbation, the wind
and the aerodynamic scale, and random actions make some episodes end early.
"""

from __future__ import annotations

import copy
import os
import pickle
import subprocess
import sys
from functools import partial
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env
from lucontrol_env.tasks.climb_data import CLIMB_FILE

REPO = Path(__file__).resolve().parents[1]
ENV = "LuChallenge1-v0"
KWARGS = {"control_dt_s": 0.5, "randomisation": "paper"}
ENV_IDS = [e for e in lucontrol_env.ENV_IDS if e != "LuClimb-v0" or CLIMB_FILE.exists()]


def make_env(env_id: str = ENV, **kwargs):
    return gym.make(env_id, **{**KWARGS, **kwargs})


def actions(n: int, seed: int = 0, dtype=np.float32) -> np.ndarray:
    """Random actions, a few of them outside [-1, 1] (clipped by the env)."""
    return np.random.default_rng(seed).uniform(-1.2, 1.2, size=(n, 2)).astype(dtype)


def mild_actions(n: int, seed: int = 0) -> np.ndarray:
    """About Challenge 1's trim controls with a little noise: a flight that does not end early."""
    noise = np.random.default_rng(seed).uniform(-0.05, 0.05, size=(n, 2))
    return (np.array([0.1, -0.9]) + noise).astype(np.float32)


def _numbers(info: dict) -> dict:
    """The numeric content of an info dict (nested dicts flattened), for exact comparison."""
    out = {}
    for key, value in info.items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": v for k, v in _numbers(value).items()})
        elif isinstance(value, np.ndarray):  # e.g. the aero scale: compared as exact bytes
            out[key] = (value.dtype.str, value.shape, value.tobytes())
        else:
            out[key] = value
    return out


def rollout(env, acts: np.ndarray, seed: int | None, options: dict | None = None) -> list:
    """Reset with ``seed`` and step through ``acts`` until the episode ends; one record per step."""
    obs, info = env.reset(seed=seed, options=options)
    records = [(obs.tobytes(), _numbers(info))]
    for a in acts:
        obs, reward, terminated, truncated, info = env.step(a)
        records.append((obs.tobytes(), reward, terminated, truncated, _numbers(info)))
        if terminated or truncated:
            break
    return records


# ------------------------------------------------------------------------------ reset / step
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_flight_after_any_history(env_id):
    acts = actions(400)
    a = make_env(env_id)
    first = rollout(a, acts, seed=7)
    b = make_env(env_id)
    rollout(b, actions(30, seed=1), seed=3)  # another flight first
    b.reset(seed=99)
    assert rollout(b, acts, seed=7) == first
    assert rollout(a, acts, seed=7) == first  # and again on the same env


def test_unseeded_resets_continue_the_seeded_stream():
    a, b = make_env(), make_env()
    a.reset(seed=5)
    b.reset(seed=5)
    for _ in range(4):
        assert rollout(a, actions(200), seed=None) == rollout(b, actions(200), seed=None)


def test_episode_end_metrics_are_reproduced_exactly():
    acts = actions(1000, seed=2)
    runs = [rollout(make_env(), acts, seed=11) for _ in range(2)]
    assert runs[0][-1][2] or runs[0][-1][3]  # the episode ended
    assert "episode_metrics.E_max_ft" in runs[0][-1][4]
    assert runs[0] == runs[1]


def test_float32_and_float64_actions_fly_the_same():
    acts = actions(200)
    assert rollout(make_env(), acts, seed=4) == rollout(make_env(), acts.astype(np.float64), seed=4)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_different_seeds_differ_with_randomisation(env_id):
    env = make_env(env_id)
    starts = {env.reset(seed=s)[0].tobytes() for s in range(5)}
    assert len(starts) == 5


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_without_randomisation_the_seed_does_not_matter(env_id):
    env = make_env(env_id, randomisation=None)
    acts = actions(50)
    assert rollout(env, acts, seed=1) == rollout(env, acts, seed=2)


def test_explicit_options_override_randomisation_identically():
    opts = {"perturbation": {"velocity_fps": 40.0}, "wind": "paper", "aero_scale": 0.8}
    a = rollout(make_env(), actions(100), seed=1, options=opts)
    b = rollout(make_env(), actions(100), seed=2, options=opts)
    assert a == b


# ------------------------------------------------------------------------------ copies
def _continue(env, acts):
    """Step through ``acts`` (the flight must not end meanwhile); one record per step."""
    out = []
    for a in acts:
        obs, reward, terminated, truncated, _ = env.step(a)
        out.append((obs.tobytes(), reward))
        assert not (terminated or truncated), "choose actions that keep the flight going"
    return out


def test_deepcopy_mid_flight_observations_continue_identically():
    env = make_env()
    env.reset(seed=8)
    _continue(env, mild_actions(20, seed=3))
    twin = copy.deepcopy(env)
    acts = mild_actions(60, seed=4)
    assert [r[0] for r in _continue(twin, acts)] == [r[0] for r in _continue(env, acts)]


def test_deepcopy_mid_flight_continues_identically():
    env = make_env()
    env.reset(seed=8)
    _continue(env, mild_actions(20, seed=3))
    twin = copy.deepcopy(env)
    acts = mild_actions(60, seed=4)
    assert _continue(twin, acts) == _continue(env, acts)
    base, copied = env.unwrapped, twin.unwrapped
    np.testing.assert_array_equal(copied.state, base.state)
    assert copied.episode_metrics() == base.episode_metrics()


def test_pickle_round_trip_in_process():
    env = make_env()
    env.reset(seed=8)
    _continue(env, mild_actions(10, seed=3))
    clone = pickle.loads(pickle.dumps(env))
    acts = mild_actions(40, seed=4)
    assert _continue(clone, acts) == _continue(env, acts)
    np.testing.assert_array_equal(clone.unwrapped.state, env.unwrapped.state)


# Scripts run in fresh interpreters: a crash there (reading freed or foreign memory) fails the
# test instead of the test session. ``fly`` holds about the trim controls of Challenge 1 with a
# little noise, so the 40 steps stay well inside the episode.
_PRELUDE = """
import copy, gc, pickle, sys, numpy as np, gymnasium as gym, lucontrol_env
def make():
    return gym.make("LuChallenge1-v0", control_dt_s=0.5, randomisation="paper")
def fly(env, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        a = (np.array([0.1, -0.9]) + rng.uniform(-0.05, 0.05, 2)).astype(np.float32)
        obs, reward, terminated, truncated, _ = env.step(a)
        out.append(np.append(obs, [reward, env.unwrapped.state[4]]))
        assert not (terminated or truncated), "episode ended early"
    return np.array(out)
"""
_PICKLE_WRITER = (
    _PRELUDE
    + """
env = make()
env.reset(seed=8)
fly(env, 10, 1)
open(sys.argv[1], "wb").write(pickle.dumps(env))
np.save(sys.argv[2], fly(env, 40, 2))
"""
)
_PICKLE_READER = (
    _PRELUDE
    + """
env = pickle.load(open(sys.argv[1], "rb"))
np.save(sys.argv[2], fly(env, 40, 2))
"""
)
_COPY_OUTLIVES_ORIGINAL = (
    _PRELUDE
    + """
ref = make()
ref.reset(seed=8)
expected = fly(ref, 40, 2)
env = make()
env.reset(seed=8)
twin = copy.deepcopy(env)
del env
gc.collect()
junk = [np.full((6001, 6), 1e9) for _ in range(20)]  # reuse the freed memory
np.testing.assert_array_equal(fly(twin, 40, 2), expected)
"""
)


def _python(script: str, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return subprocess.run(
        [sys.executable, "-c", script, *args],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=REPO,
    )


def test_pickle_round_trip_across_processes(tmp_path):
    blob, want, got = tmp_path / "env.pkl", tmp_path / "want.npy", tmp_path / "got.npy"
    p = _python(_PICKLE_WRITER, str(blob), str(want))
    assert p.returncode == 0, p.stderr
    p = _python(_PICKLE_READER, str(blob), str(got))
    assert p.returncode == 0, f"exit {p.returncode}: {p.stderr[-1000:]}"
    np.testing.assert_array_equal(np.load(got), np.load(want))


def test_deepcopy_outlives_the_original():
    p = _python(_COPY_OUTLIVES_ORIGINAL)
    assert p.returncode == 0, f"exit {p.returncode}: {p.stderr[-1500:]}"


# ------------------------------------------------------------------------------ worker processes
def _single_next_step_autoreset(seeds: list[int], acts: np.ndarray) -> tuple:
    """What a Gymnasium vector env with next-step autoreset returns, built from single envs."""
    envs = [make_env() for _ in seeds]
    obs = [e.reset(seed=s)[0] for e, s in zip(envs, seeds, strict=True)]
    done = [False] * len(envs)
    all_obs, all_rew, all_term, all_trunc = [np.stack(obs)], [], [], []
    for a in acts:
        step_obs, rew, term, trunc = [], [], [], []
        for i, env in enumerate(envs):
            if done[i]:
                o, _ = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, _ = env.step(a[i])
            done[i] = te or tr
            step_obs.append(o)
            rew.append(r)
            term.append(te)
            trunc.append(tr)
        all_obs.append(np.stack(step_obs))
        all_rew.append(rew)
        all_term.append(term)
        all_trunc.append(trunc)
    return np.stack(all_obs), np.array(all_rew), np.array(all_term), np.array(all_trunc)


def _vector_run(venv, seeds: list[int], acts: np.ndarray) -> tuple:
    obs, _ = venv.reset(seed=seeds)
    all_obs, all_rew, all_term, all_trunc = [obs], [], [], []
    for a in acts:
        obs, rew, term, trunc, _ = venv.step(a)
        all_obs.append(obs)
        all_rew.append(rew)
        all_term.append(term)
        all_trunc.append(trunc)
    return np.stack(all_obs), np.array(all_rew), np.array(all_term), np.array(all_trunc)


@pytest.fixture(scope="module")
def worker_actions():
    """300 steps of 2 envs: 2.5 episodes each at most, some ending early."""
    return actions(600, seed=21).reshape(300, 2, 2)


def test_async_vector_env_workers_fly_the_single_env_bit_for_bit(worker_actions):
    seeds = [11, 12]
    expected = _single_next_step_autoreset(seeds, worker_actions)
    assert expected[2].any() or expected[3].any()  # the run crosses episode boundaries
    venv = gym.vector.AsyncVectorEnv([partial(make_env)] * 2, context="fork")
    try:
        got = _vector_run(venv, seeds, worker_actions)
    finally:
        venv.close()
    for e, g in zip(expected, got, strict=True):
        np.testing.assert_array_equal(g, e)


def test_async_vector_env_spawned_workers_match_forked_ones(worker_actions):
    acts = worker_actions[:40]
    runs = []
    for context in ("fork", "spawn"):
        venv = gym.vector.AsyncVectorEnv([partial(make_env)] * 2, context=context)
        try:
            runs.append(_vector_run(venv, [3, 4], acts))
        finally:
            venv.close()
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


def _single_sb3_autoreset(seed: int, n_envs: int, acts: np.ndarray) -> tuple:
    """What SB3's VecEnv returns (same-step autoreset, env i seeded ``seed + i``)."""
    envs = [make_env() for _ in range(n_envs)]
    first = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])
    all_obs, all_rew, all_done, terminal = [first], [], [], []
    for a in acts:
        step_obs, rew, done = [], [], []
        for i, env in enumerate(envs):
            o, r, te, tr, _ = env.step(a[i])
            if te or tr:
                terminal.append(o)
                o, _ = env.reset()
            step_obs.append(o)
            rew.append(r)
            done.append(te or tr)
        all_obs.append(np.stack(step_obs))
        all_rew.append(rew)
        all_done.append(done)
    return np.stack(all_obs), np.array(all_rew), np.array(all_done), np.array(terminal)


def test_sb3_subproc_vec_env_workers_fly_the_single_env_bit_for_bit(worker_actions):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import SubprocVecEnv

    expected = _single_sb3_autoreset(31, 2, worker_actions)
    assert expected[2].any()
    venv = SubprocVecEnv([partial(make_env)] * 2, start_method="fork")
    try:
        venv.seed(31)
        all_obs, all_rew, all_done, terminal = [venv.reset()], [], [], []
        for a in worker_actions:
            obs, rew, done, infos = venv.step(a)
            all_obs.append(obs)
            all_rew.append(rew)
            all_done.append(done)
            terminal += [
                info["terminal_observation"] for info in infos if "terminal_observation" in info
            ]
    finally:
        venv.close()
    np.testing.assert_array_equal(np.stack(all_obs), expected[0])
    rewards = np.array(all_rew)
    np.testing.assert_array_equal(rewards, expected[1].astype(rewards.dtype))
    np.testing.assert_array_equal(np.array(all_done), expected[2])
    np.testing.assert_array_equal(np.array(terminal), expected[3])
