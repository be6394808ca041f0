"""Stable-Baselines3 on the batched environment: a ``VecEnv`` over ``LuVectorEnv``.

SB3's algorithms talk to a ``VecEnv``: ``reset() -> obs``, ``step(actions) -> (obs, rewards,
dones, infos)`` with a list of one info dict per environment, an environment that ends reset in
the same call, its last observation in ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` telling a time limit from a real termination (as
``DummyVecEnv`` does). ``LuSB3VecEnv`` gives exactly that over one ``LuVectorEnv`` run
in ``SAME_STEP`` autoreset mode, so a whole rollout step of N aircraft is one compiled call.

At episode end ``infos[i]`` also holds the single env's ``episode_metrics`` and
``termination_reason`` and (``monitor=True``) SB3's ``episode`` record ``{"r", "l", "t"}``, which
fills the algorithms' ``ep_info_buffer`` as ``Monitor``/``VecMonitor`` would; wrapping in
``VecMonitor`` works too (it then writes the record itself).

Example::

    from stable_baselines3 import PPO
    from lucontrol_env.envs.sb3_vec import make_sb3_vec_env

    env = make_sb3_vec_env("LuChallenge1-v0", n_envs=64, seed=0)
    PPO("MlpPolicy", env).learn(100_000)
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from lucontrol_env.envs.vector_env import LuVectorEnv, make_vector_env


class LuSB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` view of a ``LuVectorEnv`` created with ``autoreset_mode="SameStep"``.

    Args:
        venv: The batched environment.
        monitor: Add SB3's ``episode`` record (return, length, wall time) at every episode end.

    Attributes shared by all environments (``get_attr``, ``set_attr``, ``env_method``) are those
    of the vector environment, or else of its ``FlightConfig``.

    Raises:
        ValueError: If ``venv`` is not a ``LuVectorEnv`` in ``SAME_STEP`` mode.
    """

    def __init__(self, venv: LuVectorEnv, *, monitor: bool = True) -> None:
        if not isinstance(venv, LuVectorEnv):
            raise ValueError(f"venv must be a LuVectorEnv; got {type(venv).__name__}")
        if venv.autoreset_mode is not AutoresetMode.SAME_STEP:
            raise ValueError(
                "SB3 resets ended environments in the same step: create the LuVectorEnv with "
                "autoreset_mode='SameStep' (make_sb3_vec_env does)"
            )
        self.venv = venv
        self.monitor = bool(monitor)
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None
        self._returns = np.zeros(venv.num_envs)
        self._lengths = np.zeros(venv.num_envs, dtype=np.int64)
        self._start = time.time()

    # ------------------------------------------------------------------ VecEnv API
    def reset(self) -> np.ndarray:
        """Reset every environment with the seeds of ``seed()`` and options of ``set_options()``."""
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        groups: dict[str, list[int]] = {}
        for i, opt in enumerate(self._options):
            groups.setdefault(repr(opt), []).append(i)
        if len(groups) == 1:
            obs, info = self.venv.reset(seed=seeds, options=self._options[0] or None)
        else:  # different options per environment: one masked reset per distinct option set
            for members in groups.values():
                mask = np.zeros(self.num_envs, dtype=bool)
                mask[members] = True
                obs, info = self.venv.reset(
                    seed=seeds, options={**self._options[members[0]], "reset_mask": mask}
                )
        self.reset_infos = [_reset_info(info, i) for i in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions for ``step_wait``."""
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        """Step all environments; ended ones are reset, their last observation kept in ``infos``."""
        if self._actions is None:
            raise RuntimeError("call step_async(actions) before step_wait()")
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        self._returns += rewards
        self._lengths += 1
        infos: list[dict[str, Any]] = [{"TimeLimit.truncated": False} for _ in range(self.num_envs)]
        if dones.any():
            final_obs = info["final_obs"]
            now = round(time.time() - self._start, 6)
            for i in np.flatnonzero(dones):
                d = infos[i]
                d["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                d["terminal_observation"] = final_obs[i].copy()
                summary = self.venv.episode_summaries[int(i)]
                d["episode_metrics"] = summary
                d["termination_reason"] = summary["reason"]
                if self.monitor:
                    d["episode"] = {
                        "r": float(self._returns[i]),
                        "l": int(self._lengths[i]),
                        "t": now,
                    }
                self.reset_infos[i] = _reset_info(info, int(i))
            self._returns[dones] = 0.0
            self._lengths[dones] = 0
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        """Close the vector environment."""
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """No rendering: one ``None`` per environment."""
        return [None] * self.num_envs

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute (shared by all environments) once per selected environment."""
        value = getattr(self._owner(attr_name), attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute for all environments (they share it; ``indices`` must select all)."""
        self._require_all(indices, "set_attr")
        setattr(self._owner(attr_name), attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        """Call a method of the vector environment (or its config) once per selected env."""
        method = getattr(self._owner(method_name), method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """The environments are not wrapped: ``False`` for each."""
        return [False for _ in self._get_indices(indices)]

    # ------------------------------------------------------------------ helpers
    def _owner(self, name: str) -> Any:
        if hasattr(self.venv, name):
            return self.venv
        if hasattr(self.venv.config, name):
            return self.venv.config
        raise AttributeError(f"neither LuVectorEnv nor its config has an attribute {name!r}")

    def _require_all(self, indices: VecEnvIndices, what: str) -> None:
        chosen = list(self._get_indices(indices))
        if sorted(chosen) != list(range(self.num_envs)):
            raise ValueError(f"{what}: the environments share their attributes; select all of them")


def make_sb3_vec_env(
    env_id: str, n_envs: int = 1, *, seed: int | None = None, monitor: bool = True, **kwargs: Any
) -> LuSB3VecEnv:
    """An SB3 ``VecEnv`` of ``n_envs`` batched copies of ``env_id``.

    Args:
        env_id: A registered Lu id.
        n_envs: Number of environments.
        seed: Seed of the first reset (environment i gets ``seed + i``), or ``None``.
        monitor: Add SB3's ``episode`` records (see ``LuSB3VecEnv``).
        **kwargs: Arguments of the single environment (and ``n_threads``; ``step_info``, default
            ``False``: the adapter's infos carry only what SB3 reads, the episode ends).
    """
    # SB3 reads only the infos of episode ends: the per-step ones are not built unless asked for
    kwargs.setdefault("step_info", False)
    venv = make_vector_env(n_envs, env_id=env_id, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    env = LuSB3VecEnv(venv, monitor=monitor)
    if seed is not None:
        env.seed(seed)
    return env


def _env_info(info: dict[str, Any], i: int) -> dict[str, Any]:
    """Environment i's entries of a vector info dict (``_key`` masks respected, nested dicts too)."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if key.startswith("_"):
            continue
        mask = info.get(f"_{key}")
        if mask is not None and not mask[i]:
            continue
        if isinstance(value, dict):
            out[key] = _env_info(value, i)
        else:
            v = value[i]
            out[key] = v.item() if isinstance(v, np.generic) else v
            if isinstance(v, np.ndarray):
                out[key] = v.tolist()
    return out


def _reset_info(info: dict[str, Any], i: int) -> dict[str, Any]:
    """Environment i's reset info (as the single env's ``reset`` returns it)."""
    keys = ("perturbation", "wind", "aero_scale")
    return _env_info({k: v for k, v in info.items() if k.lstrip("_") in keys}, i)
