"""RLlib's PPO on LuClimb-v0 with a remote env runner (baselines/rl/rllib_ppo.py): one training
iteration on a real local Ray instance, with the plain id (registered) and LuControl's batched
vector env in the runner, and with the module-qualified id. Skipped without Ray or torch."""

from __future__ import annotations

import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("torch")
pytest.importorskip("ray.rllib.algorithms.ppo")

from baselines.rl.rllib_ppo import ppo_config, rllib_env_id  # noqa: E402


@pytest.fixture(scope="module")
def cluster() -> None:
    """A local Ray instance with 2 CPUs (the learner here, one env runner)."""
    ray.init(
        address="local",  # a new instance, even if a `ray start` cluster runs on the machine
        num_cpus=2,
        include_dashboard=False,
        object_store_memory=100 * 2**20,
    )
    try:
        yield
    finally:
        ray.shutdown()


def _one_iteration(config) -> tuple[dict, list[str]]:
    algo = config.build_algo()
    try:
        result = algo.train()
        env_types = algo.env_runner_group.foreach_env_runner(
            lambda runner: type(runner.env.unwrapped).__name__, local_env_runner=False
        )
    finally:
        algo.stop()
    return result, env_types


def test_qualified_id_is_what_a_runner_can_make() -> None:
    assert rllib_env_id("LuClimb-v0") == "lucontrol_env:LuClimb-v0"
    assert rllib_env_id("lucontrol_env:LuClimb-v0") == "lucontrol_env:LuClimb-v0"
    with pytest.raises(ValueError, match="unknown env 'CartPole-v1'"):
        rllib_env_id("CartPole-v1")


def test_plain_id_on_a_remote_runner_with_the_batched_vector_env(cluster: None) -> None:
    config = ppo_config(
        "LuClimb-v0", register=True, num_env_runners=1, num_envs_per_env_runner=4,
        train_batch_size=400, minibatch_size=100, num_epochs=1,
    )  # fmt: skip
    assert config.env == "LuClimb-v0"
    result, env_types = _one_iteration(config)
    runners = result["env_runners"]
    assert env_types == ["LuVectorEnv"], "one remote runner, stepping LuControl's vector env"
    assert runners["num_env_steps_sampled"] >= 400
    assert runners["num_episodes"] >= 1 and runners["episode_len_max"] > 0
    assert result["learners"]["default_policy"]["num_module_steps_trained"] > 0


@pytest.mark.slow
def test_module_qualified_id_with_gymnasium_sync_vector_env(cluster: None) -> None:
    config = ppo_config(
        "LuClimb-v0", native_vector=False, num_env_runners=1, num_envs_per_env_runner=2,
        train_batch_size=400, minibatch_size=100, num_epochs=1,
    )  # fmt: skip
    assert config.env == "lucontrol_env:LuClimb-v0"
    result, env_types = _one_iteration(config)
    assert env_types == ["SyncVectorEnv"]
    assert result["env_runners"]["num_env_steps_sampled"] >= 400
