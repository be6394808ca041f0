"""The envs the way Gymnasium, SB3 and TorchRL users drive them: an unknown keyword is a TypeError,
``max_episode_steps`` truncations carry the benchmark metrics, the native vector env takes
``max_episode_steps``, gives per-step info as the sync vector env does, and renders."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401 - registers the ids

ENV = "LuChallenge1-v0"
METRICS = ("E_bar_ft", "E_max_ft", "crashed", "departed")


def test_unknown_keyword_is_a_type_error_in_pythons_words():
    with pytest.raises(TypeError, match="got an unexpected keyword argument 'frameskip'"):
        gym.make(ENV, frameskip=1)


def test_max_episode_steps_truncation_carries_the_metrics_of_the_flight_so_far():
    env = gym.make(ENV, max_episode_steps=7)
    env.reset(seed=0)
    for _ in range(7):
        _, _, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
    assert truncated and not terminated
    base = env.unwrapped.episode_metrics()
    assert info["E_max_ft"] == base["E_max_ft"] > 0.0
    assert info["E_bar_ft"] == pytest.approx(base["E_bar_ft"])
    assert info["crashed"] is False and info["departed"] is False


def test_incremental_id_moves_the_controls_by_at_most_the_gain():
    env = gym.make("LuChallenge1Incremental-v0", control_dt_s=0.1, increment_gain=0.25)
    assert env.unwrapped.control_dt_s == 0.1
    obs, _ = env.reset(seed=0)
    obs2, *_ = env.step(np.ones(2, dtype=np.float32))
    np.testing.assert_allclose(obs2[36:38], np.minimum(obs[36:38] + 0.25, 1.0), atol=1e-6)
    with pytest.raises(ValueError, match="increment_gain"):
        gym.make("LuChallenge1Incremental-v0", increment_gain=0.0)


@pytest.mark.parametrize("mode", ["NextStep", "same_step", "DISABLED"])
def test_native_vector_env_truncates_at_max_episode_steps_with_metrics(mode):
    venv = gym.make_vec(ENV, num_envs=3, vectorization_mode="vector_entry_point",
                        max_episode_steps=5, autoreset_mode=mode)  # fmt: skip
    venv.reset(seed=0)
    for _ in range(5):
        _, _, terminated, truncated, info = venv.step(np.zeros((3, 2)))
    assert truncated.all() and not terminated.any()
    ended = info["final_info"] if mode == "same_step" else info
    assert (ended["episode_metrics"]["reason"] == "max_episode_steps reached").all()
    assert (ended["episode_metrics"]["E_max_ft"] > 0).all()


def test_native_vector_env_step_info_matches_the_sync_vector_env():
    actions = np.tile(np.array([[0.1, 0.3]]), (2, 1))
    native = gym.make_vec(ENV, num_envs=2, vectorization_mode="vector_entry_point", step_info=True)
    sync = gym.make_vec(ENV, num_envs=2, vectorization_mode="sync")
    native.reset(seed=3)
    sync.reset(seed=3)
    for _ in range(3):
        a = native.step(actions)[-1]
        b = sync.step(actions)[-1]
    public = {k for k in b if not k.startswith("_")}
    assert public <= set(a)
    for key in public | set(METRICS):
        np.testing.assert_allclose(np.asarray(a[key], float), np.asarray(b[key], float), rtol=1e-12)


def test_native_vector_env_renders_env_0_as_the_single_env_does():
    venv = gym.make_vec(ENV, num_envs=2, vectorization_mode="vector_entry_point",
                        render_mode="rgb_array")  # fmt: skip
    single = gym.make(ENV, render_mode="rgb_array")
    venv.reset(seed=0)
    single.reset(seed=0)
    for _ in range(4):
        venv.step(np.full((2, 2), 0.2))
        single.step(np.full(2, 0.2))
    frame = venv.render()
    assert frame.shape == (320, 480, 3) and frame.dtype == np.uint8
    np.testing.assert_array_equal(frame, single.render())


def test_torchrl_gym_env_passes_check_env_specs_single_and_batched():
    pytest.importorskip("torchrl")
    from torchrl.envs import GymEnv, GymWrapper
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(ENV)
    check_env_specs(env)
    td = env.rollout(5)
    assert td["next", "reward"].shape == (5, 1)
    check_env_specs(GymEnv(ENV, num_envs=2))
    # TorchRL takes a native vector env in SAME_STEP or DISABLED autoreset mode (Gymnasium's
    # default NEXT_STEP is refused by TorchRL itself).
    native = gym.make_vec(ENV, num_envs=2, vectorization_mode="vector_entry_point",
                          autoreset_mode="disabled")  # fmt: skip
    wrapped = GymWrapper(native)
    check_env_specs(wrapped)
    assert wrapped.rollout(4, break_when_any_done=False)["next", "reward"].shape == (2, 4, 1)


def test_fly_flies_an_agent_at_its_own_control_interval_and_prints_it():
    pytest.importorskip("stable_baselines3")
    import json

    from cli_run import run_lucontrol

    p = run_lucontrol("fly", ENV, "--policy", "ppo-climb-s0", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["control_dt_s"] == 0.1  # the interval it was trained at, not the env's 0.02 s
    p = run_lucontrol("fly", ENV, "--policy", "trim-hold", "--json")
    assert json.loads(p.stdout)["control_dt_s"] == 0.02
