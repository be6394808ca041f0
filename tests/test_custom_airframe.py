"""A custom airframe is trimmed and flown with its own tables, never the shipped ones."""

from __future__ import annotations

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env  # noqa: F401
from lucontrol_env.data.airframe_design import DESIGN
from lucontrol_env.data.build_tables import build
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.trim import solve_trim


@pytest.fixture(scope="module")
def weak_airframe(tmp_path_factory):
    """The shipped design with 70 % of its static thrust (other tables, other trim throttle)."""
    out = tmp_path_factory.mktemp("weak")
    npz, manifest = build(out, replace(DESIGN, thrust_sls_max_lbf=0.7 * DESIGN.thrust_sls_max_lbf))
    return load_airframe(npz, manifest)


def test_task_env_starts_at_the_custom_airframes_trim(weak_airframe) -> None:
    shipped = gym.make("LuChallenge2-v0").unwrapped
    custom = gym.make("LuChallenge2-v0", airframe=weak_airframe).unwrapped
    own = solve_trim(weak_airframe, 39_800.0, 1.4)
    assert custom.reference.initial_control[1] == pytest.approx(own.throttle_deg)
    assert custom.reference.initial_control[1] > shipped.reference.initial_control[1] + 1.0


def test_custom_airframe_flies_level_at_its_trim(weak_airframe) -> None:
    """Holding the custom trim controls keeps the custom aircraft level for 5 s (to 2 ft)."""
    env = gym.make("LuChallenge2-v0", airframe=weak_airframe)
    obs, _ = env.reset(seed=0)
    e = env.unwrapped
    hold = (2.0 * (e.reference.initial_control - e._lower) / (e._upper - e._lower) - 1.0).astype(
        np.float32
    )
    h0 = float(e._x[4])
    for _ in range(int(5.0 / e.control_dt_s)):
        obs, _, terminated, truncated, _ = env.step(hold)
        assert not (terminated or truncated)
    assert abs(float(e._x[4]) - h0) < 2.0
