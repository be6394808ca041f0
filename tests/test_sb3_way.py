"""Every shipped agent loaded the Stable-Baselines3 way (``PPO.load`` / ``SAC.load`` + its
VecNormalize statistics + the env its metadata names, through ``evaluate_policy``) flies exactly as
LuControl's own loader and rollout fly it, on the same seeds."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.evaluation import evaluate_policy  # noqa: E402
from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

import lucontrol_env  # noqa: E402, F401 - registers the ids
from baselines.pretrained import load_pretrained, pretrained_info, pretrained_names  # noqa: E402
from lucontrol_env.envs.rollout import fly  # noqa: E402

AGENTS = pretrained_names()


def plain_id(meta: dict) -> str:
    """The env id an agent is evaluated on (the first of several it was trained on)."""
    return (meta.get("env_ids") or [meta["env_id"]])[0]


#: Steps per flight in the default suite (a max_episode_steps truncation); the slow test flies whole
#: episodes.
SHORT_STEPS = 60


def sb3_episodes(name: str, seed: int, n_episodes: int, max_steps: int | None) -> list[dict]:
    """Fly ``name`` the SB3 way; per episode its return and the metrics in the final info."""
    import stable_baselines3

    meta = pretrained_info(name)
    with open(meta["path"].removesuffix(".zip") + ".json") as fh:
        on_disk = json.load(fh)
    env_spec = on_disk.get("sb3_env") or meta["sb3_env"]
    kwargs = {**env_spec["env_kwargs"], "randomisation": "paper"}
    if max_steps is not None:
        kwargs["max_episode_steps"] = max_steps
    venv = make_vec_env(env_spec["env_id"], n_envs=1, seed=seed, env_kwargs=kwargs)
    if meta["vecnormalize"]:
        venv = VecNormalize.load(meta["vecnormalize"], venv)
        venv.training, venv.norm_reward = False, False
    model = getattr(stable_baselines3, meta["algo"].upper()).load(meta["path"], device="cpu")
    ends: list[dict] = []

    def keep_final_info(locals_: dict, _globals: dict) -> None:
        if locals_["done"]:
            ends.append(locals_["info"])

    returns, lengths = evaluate_policy(
        model, venv, n_eval_episodes=n_episodes, deterministic=True,
        return_episode_rewards=True, callback=keep_final_info,
    )  # fmt: skip
    return [
        {"return": r, "steps": n, "E_bar_ft": i["E_bar_ft"], "E_max_ft": i["E_max_ft"]}
        for r, n, i in zip(returns, lengths, ends, strict=True)
    ]


def own_episodes(name: str, seed: int, n_episodes: int, max_steps: int | None) -> list[dict]:
    """Fly ``name`` through LuControl's loader (``load_pretrained``) and rollout."""
    policy = load_pretrained(name)
    meta = pretrained_info(name)
    env = gym.make(
        plain_id(meta), control_dt_s=policy.control_dt_s, randomisation="paper",
        max_episode_steps=max_steps,
    )  # fmt: skip
    out = []
    for k in range(n_episodes):
        rec = fly(env, policy, seed=seed if k == 0 else None)
        out.append({
            "return": float(rec.rewards.sum()), "steps": rec.rewards.size,
            "E_bar_ft": rec.metrics["E_bar_ft"], "E_max_ft": rec.metrics["E_max_ft"],
        })  # fmt: skip
    return out


def test_every_shipped_agent_names_its_own_env_and_statistics():
    assert AGENTS, "no shipped agents found"
    for name in AGENTS:
        meta = pretrained_info(name)
        spec = meta["sb3_env"]
        env = gym.make(spec["env_id"], **spec["env_kwargs"])
        assert env.unwrapped.control_dt_s == pytest.approx(meta["control_dt_s"])
        if meta.get("action_transform"):
            assert spec["env_id"].endswith("Incremental-v0")
            assert env.get_wrapper_attr("gain") == meta["action_transform"]["gain"]
        assert meta["vecnormalize"] is not None


#: One agent per algorithm in the default suite; every agent with -m slow.
FIRST_PER_ALGO = sorted({pretrained_info(n)["algo"]: n for n in reversed(AGENTS)}.values())


@pytest.mark.parametrize(
    "name",
    [n if n in FIRST_PER_ALGO else pytest.param(n, marks=pytest.mark.slow) for n in AGENTS],
)
def test_sb3_load_and_evaluate_policy_fly_as_lucontrol_does(name):
    sb3 = sb3_episodes(name, seed=7, n_episodes=2, max_steps=SHORT_STEPS)
    own = own_episodes(name, seed=7, n_episodes=2, max_steps=SHORT_STEPS)
    for a, b in zip(sb3, own, strict=True):
        assert a["steps"] == b["steps"]
        for key in ("return", "E_bar_ft", "E_max_ft"):
            assert a[key] == pytest.approx(b[key], rel=1e-5, abs=1e-6), key


@pytest.mark.slow
@pytest.mark.parametrize("name", AGENTS)
def test_sb3_way_gives_the_leaderboard_numbers_on_whole_flights(name):
    from benchmarks.leaderboard.flights import fly_cases
    from lucontrol_env.tasks.suites import Case

    meta = pretrained_info(name)
    spec = meta["sb3_env"]
    venv = make_vec_env(spec["env_id"], n_envs=1, env_kwargs=spec["env_kwargs"])
    venv = VecNormalize.load(meta["vecnormalize"], venv)
    venv.training, venv.norm_reward = False, False
    import stable_baselines3

    model = getattr(stable_baselines3, meta["algo"].upper()).load(meta["path"], device="cpu")
    ends: list[dict] = []
    evaluate_policy(
        model, venv, n_eval_episodes=1, deterministic=True,
        callback=lambda loc, _g: ends.append(loc["info"]) if loc["done"] else None,
    )  # fmt: skip
    _, results = fly_cases(name, plain_id(meta), [Case(plain_id(meta), "nominal")])
    board = results[0].metrics
    assert np.isclose(ends[0]["E_bar_ft"], board["E_bar_ft"], rtol=1e-5)
    assert np.isclose(ends[0]["E_max_ft"], board["E_max_ft"], rtol=1e-5)
    assert ends[0]["crashed"] == board["crashed"]
