"""A flight's kernels compile in two processes on a fresh cache, and compiling changes nothing.

``lucontrol_env.envs.compile_ahead`` has a second process compile the env's step while the
caller compiles its policy and the start of a flight; ``compile_kernels`` of the env and of Lu's
policies compile without flying. What is flown afterwards must be bit for bit what is flown
without them.
"""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401  (registers the ids)
from baselines.registry import make_policy
from lucontrol_env.envs.compile_ahead import compile_for_flight, step_ahead
from lucontrol_env.envs.rollout import fly
from tests.cli_run import run_lucontrol

ENV_ID = "LuChallenge1-v0"


def _flight(policy_name: str, compile_first: bool) -> dict[str, np.ndarray]:
    env = gym.make(ENV_ID)
    policy = make_policy(policy_name, ENV_ID, env)
    if compile_first:
        policy.compile_kernels()
        env.unwrapped.compile_kernels()
    record = fly(env, policy, seed=3)
    return {"state": record.state, "controls": record.controls, "rewards": record.rewards}


@pytest.mark.parametrize("policy_name", ["lu2", "lu3"])
def test_compiling_first_flies_the_same_flight_bit_for_bit(policy_name: str):
    plain, compiled = _flight(policy_name, False), _flight(policy_name, True)
    for key, values in plain.items():
        assert np.array_equal(values, compiled[key]), key


def test_the_second_process_compiles_the_step_and_the_flight_is_the_same(monkeypatch):
    monkeypatch.setenv("LUCONTROL_COMPILE_AHEAD", "1")  # start it on this (warm) cache too
    env = gym.make(ENV_ID, wind="paper")
    policy = make_policy("lu3", ENV_ID, env)
    assert compile_for_flight(ENV_ID, {"wind": "paper"}, env, policy)
    ahead = fly(env, policy, seed=1).metrics
    monkeypatch.setenv("LUCONTROL_COMPILE_AHEAD", "0")
    env = gym.make(ENV_ID, wind="paper")
    policy = make_policy("lu3", ENV_ID, env)
    assert not compile_for_flight(ENV_ID, {"wind": "paper"}, env, policy)
    assert fly(env, policy, seed=1).metrics == ahead


def test_the_command_line_flies_the_same_with_and_without_the_second_process(monkeypatch):
    out = {}
    for mode in ("1", "0"):
        monkeypatch.setenv("LUCONTROL_COMPILE_AHEAD", mode)
        proc = run_lucontrol("fly", ENV_ID, "--policy", "lu1", "--json")
        assert proc.returncode == 0, proc.stderr
        out[mode] = json.loads(proc.stdout)
    assert out["1"] == out["0"]


def test_a_bad_setting_is_refused_with_what_is_allowed(monkeypatch):
    monkeypatch.setenv("LUCONTROL_COMPILE_AHEAD", "yes")
    with pytest.raises(ValueError, match="LUCONTROL_COMPILE_AHEAD must be 0, 1 or unset"):
        step_ahead(ENV_ID)
