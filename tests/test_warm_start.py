"""The behaviour-cloning warm start: labels in the agent's action space, DAgger's mixture, the fit,
and a training run that starts from it."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from baselines.rl.demonstrations import Rollout, fly_labelled  # noqa: E402
from baselines.rl.warm_start import WarmStartSpec  # noqa: E402
from lucontrol_env.envs.sb3_vec import make_sb3_vec_env  # noqa: E402
from lucontrol_env.envs.wrappers import (  # noqa: E402
    INCREMENT_GAIN,
    env_to_incremental_action,
    incremental_to_env_action,
)
from lucontrol_env.sim.observation import OBS_DIM, OBS_SLICES  # noqa: E402


def _obs_with_previous(prev: np.ndarray) -> np.ndarray:
    obs = np.zeros((len(prev), OBS_DIM), dtype=np.float32)
    obs[:, OBS_SLICES["previous_action"]] = prev
    return obs


#: A tiny run's environment side: one Challenge task, incremental actions, its metrics.
_TINY_ENV = {
    "env_kwargs": {"control_dt_s": 0.1, "randomisation": "paper"},
    "env_wrapper": ["baselines.rl.wrappers.IncrementalAction",
                    "baselines.rl.wrappers.EpisodeMetricsInfo"],
}  # fmt: skip


def _tiny_run(tmp_path, algo, entry, timesteps):
    """Train ``algo`` on ``LuChallenge1-v0`` with ``entry`` (plus ``_TINY_ENV``) for
    ``timesteps`` steps, natively vectorised, with no evaluation or checkpoints."""
    import yaml

    from baselines.rl.config import TrainConfig
    from baselines.rl.train import train

    hp = tmp_path / f"{algo}_ws.yml"
    hp.write_text(yaml.safe_dump({"LuChallenge1-v0": {**entry, **_TINY_ENV}}))
    cfg = TrainConfig(
        algo=algo, env_id="LuChallenge1-v0", hyperparams_file=str(hp), total_timesteps=timesteps,
        seed=0, out_dir=str(tmp_path / "runs"), vectorization="native", eval_freq=0,
        progress_bar=False, tensorboard=False, checkpoint_freq=0,
    )  # fmt: skip
    return train(cfg)


def test_incremental_label_inverts_the_action_map_and_cuts_larger_moves():
    rng = np.random.default_rng(0)
    prev = rng.uniform(-1, 1, (200, 2)).astype(np.float32)
    obs = _obs_with_previous(prev)
    inc = rng.uniform(-1, 1, (200, 2)).astype(np.float32)
    target = incremental_to_env_action(obs, inc)
    label = env_to_incremental_action(obs, target)
    # the env action the label gives back is the target (the move is within the gain)
    np.testing.assert_allclose(incremental_to_env_action(obs, label), target, atol=1e-6)
    far = np.clip(prev + 3 * INCREMENT_GAIN, -1, 1)
    cut = env_to_incremental_action(obs, far)
    assert np.all(np.abs(cut) <= 1.0)
    moved = far - prev > INCREMENT_GAIN
    np.testing.assert_array_equal(cut[moved], 1.0)


def test_returns_are_discounted_to_each_episode_end():
    rewards = np.array([[1.0], [2.0], [3.0], [4.0]])
    dones = np.array([[0.0], [1.0], [0.0], [0.0]])
    ro = Rollout(
        observations=np.zeros((4, 1, OBS_DIM), np.float32), labels=np.zeros((4, 1, 2), np.float32),
        rewards=rewards, dones=dones, complete=np.array([[True], [True], [False], [False]]),
        expert_steps=np.ones((4, 1), bool), episode_e_max_ft=[],
        actions=np.zeros((4, 1, 2), np.float32),
        next_observations=np.zeros((4, 1, OBS_DIM), np.float32), timeouts=np.zeros((4, 1), bool),
    )  # fmt: skip
    g = ro.returns(0.5, lambda r: r)
    np.testing.assert_allclose(g[:, 0], [1 + 0.5 * 2, 2, 3 + 0.5 * 4, 4])


class _HoldPrevious:
    """An expert that asks for a fixed env action."""

    def __init__(self, action):
        self.action = np.asarray(action, np.float32)
        self.calls = 0

    def predict(self, obs, episode_start=None, deterministic=True):
        self.calls += 1
        return np.tile(self.action, (obs.shape[0], 1)), None


def _venv(n):
    from baselines.rl.vec_wrappers import VecIncrementalAction

    return VecIncrementalAction(make_sb3_vec_env("LuChallenge1-v0", n, seed=3, control_dt_s=0.1))


def test_a_labelled_rollout_flies_every_copy_to_an_episode_end_with_the_expert_mixture():
    expert = _HoldPrevious([0.1, 0.9])
    venv = _venv(3)
    learner_actions = []

    def learner(obs):
        a = np.zeros((obs.shape[0], 2), np.float32)
        learner_actions.append(a)
        return a

    ro = fly_labelled(venv, expert, learner, 0.5, np.random.default_rng(1))
    venv.close()
    t, n = ro.rewards.shape
    assert n == 3 and ro.observations.shape == (t, 3, OBS_DIM)
    assert ro.dones.any(axis=0).all()  # every copy ended an episode
    assert 0.3 < ro.expert_steps.mean() < 0.7 and learner_actions
    # each label is the increment toward the expert's env action from the observed previous one
    want = env_to_incremental_action(ro.observations, np.broadcast_to(expert.action, (t, 3, 2)))
    np.testing.assert_allclose(ro.labels, want)
    assert np.all(np.isfinite(ro.rewards)) and len(ro.episode_e_max_ft) >= 3
    # the flown action is the label where the expert flew, the learner's elsewhere
    np.testing.assert_array_equal(ro.actions[ro.expert_steps], ro.labels[ro.expert_steps])
    np.testing.assert_array_equal(ro.actions[~ro.expert_steps], 0.0)
    # the next observation is the following step's, except at an episode's end (its last one)
    going = ro.dones[:-1] < 0.5
    np.testing.assert_array_equal(ro.next_observations[:-1][going], ro.observations[1:][going])
    ended = ro.dones > 0.5
    assert not np.array_equal(ro.next_observations[ended], ro.observations[1:][ended[:-1]])
    assert ro.timeouts.dtype == bool and not ro.timeouts[~ended].any()
    with pytest.raises(ValueError, match="learner"):
        fly_labelled(_venv(1), expert, None, 0.5, np.random.default_rng(1))


@pytest.mark.parametrize(
    "bad",
    [
        {"rounds": 0},
        {"beta_decay": 1.5},
        {"epochs": 2.5},
        {"expert": ""},
        {"colour": 1},
        {"log_std": 5.0},
        {"log_std": "low"},
        {"expert_kwargs": [("sigma_altitude_ft", 50.0)]},
        {"expert_kwargs": {"sigma_altitude_ft": 50.0}, "expert": "my_module:Policy"},
    ],
)
def test_bad_warm_start_settings_are_refused_by_name(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        WarmStartSpec.parse(bad)


def test_an_experts_settings_reach_it_and_unknown_ones_are_refused_by_name():
    from baselines.rl.metadata import expert_label

    spec = WarmStartSpec.parse(
        {"expert_kwargs": {"sigma_altitude_ft": 50.0, "sigma_velocity_fps": 2.0}}
    )
    expert = spec.build_expert("LuChallenge3-v0")
    np.testing.assert_allclose(expert.sigma[:2], [50.0, 2.0])
    assert expert.reference is None  # built without the env: it reads only the observation
    assert WarmStartSpec().build_expert("LuChallenge3-v0").sigma[0] == 5.0
    assert expert_label({"expert": "nmpc", "expert_kwargs": spec.expert_kwargs}) == (
        "nmpc (sigma_altitude_ft=50, sigma_velocity_fps=2)"
    )
    assert expert_label({"expert": "nmpc"}) == "nmpc"
    with pytest.raises(ValueError, match="sigma_alt.*not settings of 'nmpc'"):
        WarmStartSpec.parse({"expert_kwargs": {"sigma_alt": 1.0}}).build_expert("LuChallenge3-v0")


def test_a_run_with_a_warm_start_starts_from_the_cloned_policy(tmp_path):
    """A tiny run: the warm start fits the policy to the expert's labels (its action error falls
    from round to round's data), records itself in model.json, and leaves a policy that loads and
    flies the way the shipped agents do."""
    entry = {
        "n_envs": 2, "policy": "MlpPolicy", "n_steps": 64, "batch_size": 64, "n_epochs": 1,
        "normalize": "{'norm_obs': True, 'norm_reward': True}",
        "warm_start": {"expert": "lu1", "n_envs": 4, "rounds": 2, "epochs": 30,
                       "anchor_batches": 2},
    }  # fmt: skip
    result = _tiny_run(tmp_path, "ppo", entry, 128)
    record = result.metadata["warm_start"]
    assert record["expert"] == "lu1" and [r["round"] for r in record["rounds"]] == [0, 1]
    assert record["rounds"][0]["expert_share"] == 1.0 and record["rounds"][1]["beta"] == 0.5
    assert record["env_steps"] == sum(r["env_steps"] for r in record["rounds"]) > 0
    for r in record["rounds"]:
        assert r["action_mse"] < 0.5 * r["action_mse_before"]
    with np.load(result.run_dir / "warm_start_labels.npz") as labels:
        assert labels["observations"].shape == (record["labels"], OBS_DIM)
        assert labels["actions"].shape == (record["labels"], 2)
    saved = json.loads((result.run_dir / "warm_start.json").read_text())
    assert saved == json.loads(json.dumps(record))
    # the cloned policy loads the SB3 way and flies an episode to its end
    _flies_to_an_episode_end(result.run_dir / "warm_start_model.zip")


def _flies_to_an_episode_end(path):
    import gymnasium as gym

    from baselines.sb3_loading import load_sb3_policy

    policy = load_sb3_policy(str(path))
    env = gym.make("LuChallenge1-v0", control_dt_s=0.1)
    obs, _ = env.reset(seed=0)
    done = False
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action)
        assert np.all(np.isfinite(obs))
        done = terminated or truncated


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_anchor_pulls_the_actor_alone_toward_the_labels_before_each_rollout(algo):
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.logger import configure

    from baselines.rl.warm_start import DemonstrationAnchor, Labels

    venv = _venv(2)
    if algo == "ppo":
        model = PPO("MlpPolicy", venv, n_steps=16, batch_size=16, seed=0)
        critic = [p for name, p in model.policy.named_parameters() if "value" in name]
    else:
        model = SAC("MlpPolicy", venv, learning_starts=0, buffer_size=1000, seed=0)
        critic = list(model.policy.critic.parameters())
    model.set_logger(configure(None, []))
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(256, OBS_DIM)).astype(np.float32)
    labels = Labels(obs, np.full((256, 2), 0.5, np.float32))
    anchor = DemonstrationAnchor(labels, batches=20, batch_size=64, learning_rate=1e-3,
                                 weight=1.0, seed=0)  # fmt: skip
    anchor.init_callback(model)
    anchor.on_training_start({}, {})
    critic_before = [p.detach().clone() for p in critic]
    anchor.on_rollout_start()
    first = anchor.last_mse
    for _ in range(5):
        anchor.on_rollout_start()
    assert anchor.last_mse < 0.2 * first
    for p, q in zip(critic, critic_before, strict=True):  # the value side is left alone
        assert np.array_equal(p.detach().numpy(), q.numpy())
    venv.close()


@pytest.mark.parametrize("env_id", ["LuChallenge1-v0", "LuChallenge2-v0", "LuChallenge3-v0"])
def test_the_warm_recipe_is_the_challenge_recipe_with_a_warm_start_and_smaller_steps(env_id):
    from baselines.rl.config import HYPERPARAMS_DIR
    from baselines.rl.zoo import read_entry

    warm = read_entry(HYPERPARAMS_DIR / "ppo_challenge_warm.yml", env_id)
    base = read_entry(HYPERPARAMS_DIR / "ppo_challenge.yml", env_id)
    changed = {k for k in base.keys() | warm.keys() if base.get(k) != warm.get(k)}
    # the budget may stay the plain recipe's (task 2: 3 M steps in both)
    assert changed - {"n_timesteps"} == {
        "warm_start",
        "learning_rate",
        "clip_range",
        "policy_kwargs",
    }
    assert warm["policy_kwargs"] == base["policy_kwargs"].replace("-1.0", "-2.3")
    spec = WarmStartSpec.parse(warm["warm_start"])
    assert spec.expert == "nmpc" and spec.anchor_batches > 0


def test_warm_started_families_say_from_what_on_the_leaderboard():
    from benchmarks.leaderboard.scoring import entry_info

    warm = entry_info("ppo-warm-challenge-s0")
    assert warm["kind"] == "learned"
    mach_first = "nmpc (sigma_altitude_ft=50, sigma_velocity_fps=2)"
    assert warm["warm_start"] == {
        "LuChallenge1-v0": "nmpc",
        "LuChallenge2-v0": "nmpc",
        "LuChallenge3-v0": mach_first,
    }
    assert "warm_start" not in entry_info("ppo-challenge-s0")
    single = entry_info("ppo-warm-challenge2-s1")
    assert single["warm_start"] == {"LuChallenge2-v0": "nmpc"}
    assert entry_info("ppo-warm-challenge3-s1")["warm_start"] == {"LuChallenge3-v0": mach_first}


def test_rounds_and_runs_share_no_start():
    from baselines.rl.warm_start import round_reset_seed

    n_envs = 48
    starts = [
        {round_reset_seed(seed, r) + i for i in range(n_envs)}
        for seed in range(5)
        for r in range(4)
    ]
    flat = [s for block in starts for s in block]
    assert len(set(flat)) == len(flat)  # 20 blocks of 48 copies: 960 distinct reset seeds
    assert round_reset_seed(0, 1) == round_reset_seed(0, 1)  # a function of (seed, round) alone


def test_a_sac_run_starts_from_the_cloned_actor_critics_and_buffer(tmp_path):
    """SAC's warm start: the actor fitted to the labels and its log standard deviation to the
    setting, the target critics equal to the fitted critics, every labelled transition in the
    replay buffer, and the cloned policy loads and flies the SB3 way."""
    import torch
    from stable_baselines3 import SAC

    entry = {
        "n_envs": 2, "policy": "MlpPolicy", "learning_starts": 0, "batch_size": 64,
        "buffer_size": 50_000, "train_freq": 1, "gradient_steps": 1,
        "normalize": "{'norm_obs': True, 'norm_reward': False}",
        "warm_start": {"expert": "lu1", "n_envs": 3, "rounds": 2, "epochs": 30,
                       "anchor_batches": 1, "log_std": -2.3},
    }  # fmt: skip
    result = _tiny_run(tmp_path, "sac", entry, 32)
    record = result.metadata["warm_start"]
    assert [r["round"] for r in record["rounds"]] == [0, 1]
    for r in record["rounds"]:
        assert r["action_mse"] < 0.5 * r["action_mse_before"]
    # every transition in the buffer, n_envs (2) rows at a time
    assert record["replay_buffer_transitions"] == (record["labels"] // 2) * 2 > 0
    warm = SAC.load(result.run_dir / "warm_start_model.zip", device="cpu")
    critic, target = warm.policy.critic.state_dict(), warm.policy.critic_target.state_dict()
    assert all(torch.equal(critic[k], target[k]) for k in critic)
    with np.load(result.run_dir / "warm_start_labels.npz") as labels:
        obs = torch.as_tensor(labels["observations"][:500])
    with open(result.run_dir / "warm_start_model_vecnormalize.pkl", "rb") as f:
        import pickle

        vecnorm = pickle.load(f)
    obs = torch.as_tensor(vecnorm.normalize_obs(obs.numpy()), dtype=torch.float32)
    with torch.no_grad():
        _, log_std, _ = warm.policy.actor.get_action_dist_params(obs)
    assert abs(float(log_std.mean()) + 2.3) < 0.3  # fitted from about 0 at initialisation
    _flies_to_an_episode_end(result.run_dir / "model.zip")


def test_a_warm_start_for_an_algorithm_it_cannot_fit_is_refused_before_any_work(tmp_path):
    import yaml

    from baselines.rl.config import TrainConfig
    from baselines.rl.train import load_entry

    hp = tmp_path / "td3_ws.yml"
    hp.write_text(
        yaml.safe_dump(
            {"LuChallenge1-v0": {"n_envs": 1, "n_timesteps": 64, "policy": "MlpPolicy",
                                 "warm_start": {"expert": "lu1"}}}
        )
    )  # fmt: skip
    cfg = TrainConfig(algo="td3", env_id="LuChallenge1-v0", hyperparams_file=str(hp), seed=0,
                      out_dir=str(tmp_path / "runs"))  # fmt: skip
    with pytest.raises(ValueError, match="warm_start is for PPO and SAC; not td3"):
        load_entry(cfg)
    assert not (tmp_path / "runs").exists()
