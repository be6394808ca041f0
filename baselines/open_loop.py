"""Open-loop replay of a reference's stored optimal controls u*(t) as a policy (``open-loop``).

The paper (Sec. V) flies the optimal controls of the minimum-time climb without feedback to show
that they crash under the wind and the +-30 % aerodynamic errors. This policy reads the time from
the observation and returns u*(t + dt/2) (the midpoint of the control interval the env holds the
command over; ``dt`` is the env's control interval, 0 if unknown), mapped to the env's action in
[-1, 1]^2. It needs a reference with ``Reference.control``; Eq. 37 references have none.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from baselines.policy import BasePolicy
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.sim.action import ActionMap
from lucontrol_env.sim.observation import OBS_TIME, TIME_SCALE_S
from lucontrol_env.tasks.references import Reference


class OpenLoopPolicy(BasePolicy):
    """Replay u*(t) of a reference.

    Args:
        reference: The reference whose ``control`` is replayed.
        control_dt_s: The control interval (s) of the env it replays in, or ``None`` for the env's
            (the stored controls are held over each of their own intervals either way).
        lower: Lower control limits ``(stabilator_rad, throttle_deg)`` of the action map
            (default: those of the shipped airframe, ``ActionMap.of(load_airframe())``).
        upper: Upper control limits.

    Raises:
        ValueError: If the reference carries no reference controls.
    """

    def __init__(
        self,
        reference: Reference,
        control_dt_s: float | None = None,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> None:
        if reference.control is None:
            raise ValueError(
                f"the reference {reference.name!r} has no stored controls u*(t), so there is "
                "nothing to replay open loop; use an env whose reference has them (LuClimb-v0)"
            )
        self.reference = reference
        self.control_dt_s = None if control_dt_s is None else float(control_dt_s)
        if lower is None or upper is None:
            self.action_map = ActionMap.of(load_airframe())
        else:
            self.action_map = ActionMap(
                np.ascontiguousarray(lower, dtype=np.float64),
                np.ascontiguousarray(upper, dtype=np.float64),
            )
        self._control = np.asarray(reference.control, dtype=np.float64)

    def _predict_batch(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        """The action of the stored u*(t) (zero-order hold) for each observation."""
        t = obs[:, OBS_TIME] * TIME_SCALE_S
        # Zero-order hold, as the stored controls were applied: u*_k over [t_k, t_k+1). The small
        # offset absorbs the float32 rounding of the observed time (5e-6 s at 80 s).
        k = np.floor(t / self.reference.dt_s + 1e-3).astype(np.int64)
        u = self._control[np.clip(k, 0, self._control.shape[0] - 1)]
        return np.clip(self.action_map.to_action(u), -1.0, 1.0).astype(np.float32)


def make_open_loop(env_id: str, env: Any = None) -> OpenLoopPolicy:
    """The ``open-loop`` policy for an env (its reference, control interval and limits)."""
    if env is None:
        env = gym.make(env_id)
    base = getattr(env, "unwrapped", env)
    reference = getattr(base, "reference", None)
    dt: float | None
    if reference is None and hasattr(env, "get_attr"):
        reference = env.get_attr("reference")[0]
        dt = float(env.get_attr("control_dt_s")[0])
        airframe = env.get_attr("airframe")[0]
    else:
        dt = getattr(base, "control_dt_s", None)
        airframe = getattr(base, "airframe", None) or load_airframe()
    if not isinstance(reference, Reference):
        raise ValueError(f"the env {env_id!r} exposes no reference trajectory to replay")
    action_map = ActionMap.of(airframe)
    return OpenLoopPolicy(reference, dt, action_map.lower, action_map.upper)
