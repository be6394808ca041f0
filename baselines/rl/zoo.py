"""Read an RL Baselines3 Zoo hyperparameter entry and split it the way ``rl_zoo3`` does.

The Zoo's YAML format (rl_zoo3 2.x, ``ExperimentManager.read_hyperparameters``): one mapping per
env id (or ``default``) with the algorithm's constructor arguments plus the Zoo's own keys, which
are removed before the model is built: ``n_envs``, ``n_timesteps``, ``normalize`` (bool or a dict
literal of VecNormalize kwargs), ``env_kwargs``, ``env_wrapper`` (dotted class name),
``monitor_kwargs``, ``callback``, ``noise_type`` / ``noise_std`` (off-policy action noise);
``policy_kwargs`` may be a Python literal string; learning rates may be ``lin_<value>``.

One key is LuControl's own and removed likewise: ``warm_start`` (a mapping, or a dict literal),
the settings of a behaviour-cloning warm start from a scripted expert before training
(``baselines.rl.warm_start``); an entry with it is not an ``rl_zoo3`` entry.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml


@dataclass
class ZooEntry:
    """One env's hyperparameters, split into the Zoo's keys and the algorithm's arguments.

    Attributes:
        n_envs: Parallel environment copies.
        n_timesteps: Default training budget (environment steps).
        env_kwargs: Keyword arguments of ``gym.make``.
        normalize: VecNormalize kwargs, or ``None`` for no normalisation.
        env_wrappers: Dotted names of the per-env wrapper classes, innermost first.
        monitor_kwargs: Keyword arguments of SB3's ``Monitor``.
        callbacks: Dotted names of callback classes.
        algo_kwargs: Everything else, ready for the algorithm's constructor (``policy`` included).
        raw: The entry as read (for the metadata).
        warm_start: The ``warm_start`` settings as written, or ``None``.
    """

    n_envs: int
    n_timesteps: int
    env_kwargs: dict[str, Any]
    normalize: dict[str, Any] | None
    env_wrappers: list[str]
    monitor_kwargs: dict[str, Any]
    callbacks: list[str]
    algo_kwargs: dict[str, Any]
    raw: dict[str, Any] = field(default_factory=dict)
    warm_start: dict[str, Any] | None = None


def _literal(value: Any, name: str = "value") -> Any:
    """Evaluate a Zoo string literal such as ``"dict(net_arch=[64, 64])"`` (dicts, lists, tuples,
    numbers only); ValueError naming ``name`` if it is not one."""
    if not isinstance(value, str):
        return value
    try:
        return eval(value, {"__builtins__": {}}, {"dict": dict, "list": list, "tuple": tuple})  # noqa: S307
    except Exception as exc:  # noqa: BLE001 - any failure means the string is not such a literal
        raise ValueError(
            f"hyperparameter {name}: {value!r} is not a literal like dict(net_arch=[64, 64]) "
            f"({type(exc).__name__}: {exc})"
        ) from None


def linear_schedule(initial: float):
    """The Zoo's ``lin_<value>``: the rate falls linearly from ``initial`` to 0 over training."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def read_entry(path: str | Path, env_id: str) -> dict[str, Any]:
    """The YAML mapping for ``env_id`` (falling back to ``default``).

    Raises:
        FileNotFoundError: If the file does not exist.
        ValueError: If it has no entry for ``env_id`` and no ``default``.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"hyperparameter file {path} does not exist")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        line = f"line {where.line + 1}: " if where is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ValueError(
            f"hyperparameter file {path} is not valid YAML ({line}{problem})"
        ) from None
    except UnicodeDecodeError:
        raise ValueError(f"hyperparameter file {path} is not a text file") from None
    if not isinstance(data, dict):
        raise ValueError(
            f"hyperparameter file {path} must map env ids to entries (RL Zoo format); got "
            f"{str(data)[:40]!r}"
        )
    key = env_id if env_id in data else "default" if "default" in data else None
    if key is not None:
        if not isinstance(data[key], dict):
            raise ValueError(
                f"hyperparameter file {path}: entry {key!r} must be a mapping of hyperparameters; "
                f"got {data[key]!r}"
            )
        return dict(data[key])
    raise ValueError(f"{path} has no hyperparameters for {env_id!r} (entries: {sorted(data)})")


def split_entry(entry: dict[str, Any], n_actions: int = 2) -> ZooEntry:
    """Split a Zoo mapping into a ``ZooEntry`` (see the module docstring)."""
    hp = dict(entry)
    raw = dict(entry)
    try:
        n_envs = int(hp.pop("n_envs", 1))
        # 0 when absent: the run's budget must then be given (--timesteps).
        n_timesteps = int(float(hp.pop("n_timesteps", 0)))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"n_envs and n_timesteps must be whole numbers ({exc})") from None
    if n_envs < 1 or n_timesteps < 0:
        raise ValueError(f"n_envs must be >= 1 and n_timesteps >= 1; got {n_envs}, {n_timesteps}")
    env_kwargs = dict(hp.pop("env_kwargs", {}) or {})
    normalize = hp.pop("normalize", False)
    if isinstance(normalize, str):
        normalize = _literal(normalize, "normalize")
    if normalize is True:
        normalize = {}
    normalize_kwargs = dict(normalize) if isinstance(normalize, dict) else None
    wrapper = hp.pop("env_wrapper", None) or []
    env_wrappers = [wrapper] if isinstance(wrapper, str) else list(wrapper)
    for w in env_wrappers:
        if not isinstance(w, str):
            raise ValueError(f"env_wrapper entries must be dotted class names; got {w!r}")
    monitor_kwargs = _literal(hp.pop("monitor_kwargs", {}), "monitor_kwargs") or {}
    if not isinstance(monitor_kwargs, dict):
        raise ValueError(f"hyperparameter monitor_kwargs must be a mapping; got {monitor_kwargs!r}")
    warm_start = _literal(hp.pop("warm_start", None), "warm_start")
    if warm_start is not None and not isinstance(warm_start, dict):
        raise ValueError(f"hyperparameter warm_start must be a mapping; got {warm_start!r}")
    callback = hp.pop("callback", [])
    callbacks = [callback] if isinstance(callback, str) else list(callback or [])
    for key in ("policy_kwargs", "replay_buffer_kwargs"):
        if key in hp:
            hp[key] = _literal(hp[key], key)
    for key in ("learning_rate", "clip_range"):
        value = hp.get(key)
        if isinstance(value, str) and value.startswith("lin_"):
            try:
                hp[key] = linear_schedule(float(value[4:]))
            except ValueError:
                raise ValueError(f"hyperparameter {key}: {value!r} is not lin_<number>") from None
    if "train_freq" in hp and isinstance(hp["train_freq"], list):
        hp["train_freq"] = tuple(hp["train_freq"])
    noise_type = hp.pop("noise_type", None)
    noise_std = hp.pop("noise_std", None)
    if noise_type is not None:
        from stable_baselines3.common.noise import NormalActionNoise

        if not isinstance(noise_type, str) or noise_type.strip() != "normal":
            raise ValueError(f"only noise_type 'normal' is supported; got {noise_type!r}")
        if not isinstance(noise_std, (int, float)) or not np.isfinite(noise_std) or noise_std < 0:
            raise ValueError(f"noise_std must be a number >= 0; got {noise_std!r}")
        hp["action_noise"] = NormalActionNoise(
            mean=np.zeros(n_actions), sigma=float(noise_std) * np.ones(n_actions)
        )
    return ZooEntry(
        n_envs=n_envs,
        n_timesteps=n_timesteps,
        env_kwargs=env_kwargs,
        normalize=normalize_kwargs,
        env_wrappers=env_wrappers,
        monitor_kwargs=monitor_kwargs,
        callbacks=callbacks,
        algo_kwargs=hp,
        raw=raw,
        warm_start=warm_start,
    )


def import_object(dotted: str) -> Any:
    """``package.module.Name`` -> the object.

    For the names a user writes in a hyperparameter file (their own wrapper or callback classes,
    as in rl_zoo3): the module is the user's, so it is imported by name.
    """
    module_name, _, attr = dotted.rpartition(".")
    if not module_name:
        raise ValueError(f"expected a dotted name like package.module.Class; got {dotted!r}")
    return getattr(importlib.import_module(module_name), attr)
