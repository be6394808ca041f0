"""The expert through the agents' action map: each move cut to the gain, nothing else changed, and
the user path (a policy spec flown by ``lucontrol fly`` to its episode's end)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from cli_run import run_lucontrol  # noqa: E402

from baselines.rl.expert_ceiling import (  # noqa: E402
    ThroughActionMap,
    point_to_point_warm_expert,
    point_to_point_warm_expert_unmapped,
)
from lucontrol_env.envs.wrappers import INCREMENT_GAIN  # noqa: E402
from lucontrol_env.sim.observation import OBS_DIM, OBS_SLICES  # noqa: E402

PREV = OBS_SLICES["previous_action"]


class FixedExpert:
    """Gives the env actions it was built with, whatever the observation."""

    control_dt_s = 0.25

    def __init__(self, actions: np.ndarray) -> None:
        self.actions = actions

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.actions.astype(np.float32), state


def _observations(prev: np.ndarray) -> np.ndarray:
    obs = np.zeros((len(prev), OBS_DIM), dtype=np.float32)
    obs[:, PREV] = prev
    return obs


def test_each_move_is_the_experts_cut_to_the_gain():
    rng = np.random.default_rng(0)
    prev = rng.uniform(-1, 1, (500, 2)).astype(np.float32)
    target = rng.uniform(-1, 1, (500, 2)).astype(np.float32)
    action, _ = ThroughActionMap(FixedExpert(target)).predict(_observations(prev))
    expected = prev + np.clip(target - prev, -INCREMENT_GAIN, INCREMENT_GAIN)
    np.testing.assert_allclose(action, expected, atol=2e-6)
    assert np.all(np.abs(action - prev) <= INCREMENT_GAIN + 1e-6)
    near = np.all(np.abs(target - prev) <= INCREMENT_GAIN - 1e-3, axis=1)
    assert near.sum() > 10
    np.testing.assert_allclose(action[near], target[near], atol=2e-6)


def test_it_flies_at_the_experts_interval_unless_told():
    expert = FixedExpert(np.zeros((1, 2)))
    assert ThroughActionMap(expert).control_dt_s == 0.25
    assert ThroughActionMap(expert, control_dt_s=0.1).control_dt_s == 0.1


@pytest.mark.parametrize("gain", [0.0, -0.2, 2.5])
def test_a_gain_outside_the_range_is_refused(gain):
    with pytest.raises(ValueError, match=r"gain must be in \(0, 2\]"):
        ThroughActionMap(FixedExpert(np.zeros((1, 2))), gain=gain)


def test_the_point_to_point_expert_is_the_recipes_at_its_interval():
    policy = point_to_point_warm_expert()
    assert policy.control_dt_s == pytest.approx(0.1)
    assert policy.gain == INCREMENT_GAIN
    assert policy.expert.sigma[:2].tolist() == [5.0, 0.5]  # s_h ft, s_V ft/s
    alone = point_to_point_warm_expert_unmapped()
    assert not isinstance(alone, ThroughActionMap)
    assert alone.sigma[:2].tolist() == [5.0, 0.5] and alone.control_dt_s == pytest.approx(0.1)


def test_lucontrol_flies_it_as_a_policy_spec_to_the_episodes_end():
    spec = "baselines.rl.expert_ceiling:point_to_point_warm_expert"
    proc = run_lucontrol("fly", "LuPointToPoint-v0", "--policy", spec, "--json")
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout)
    assert out["control_dt_s"] == pytest.approx(0.1)
    assert out["finished"] and out["reason"] == "end of reference"
    assert out["time_flown_s"] == pytest.approx(out["duration_s"])
    assert np.isfinite(out["E_max_ft"]) and out["E_max_ft"] < 200.0
