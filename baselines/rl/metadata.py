"""What is recorded beside every trained model: versions, command, budget, env kwargs, results
(the model stamp itself comes from ``lucontrol_env.model.provenance.model_stamp``)."""

from __future__ import annotations

import platform
import time
from importlib import metadata as importlib_metadata
from typing import Any

from baselines.rl.config import TrainConfig
from baselines.rl.zoo import ZooEntry
from lucontrol_env.envs.config import DEFAULT_CONTROL_DT_S
from lucontrol_env.envs.wrappers import INCREMENT_GAIN
from lucontrol_env.model.provenance import model_stamp

_PACKAGES = ("lucontrol", "stable-baselines3", "torch", "gymnasium", "numpy", "numba", "rl_zoo3")


def library_versions() -> dict[str, str]:
    """Versions of Python and the libraries a model depends on (``"not installed"`` if absent)."""
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def train_command(cfg: TrainConfig, timesteps: int) -> str:
    """The ``lucontrol train`` command line that reproduces a run of ``cfg``."""
    parts = [
        "lucontrol train",
        f"--algo {cfg.algo}",
        f"--env {cfg.env_id}",
        f"--timesteps {timesteps}",
        f"--seed {cfg.seed}",
    ]
    if cfg.n_envs is not None:
        parts.append(f"--n-envs {cfg.n_envs}")
    if cfg.control_dt_s is not None:
        parts.append(f"--control-dt-s {cfg.control_dt_s:g}")
    if cfg.hyperparams_file:
        parts.append(f"--hyperparams {cfg.hyperparams_file}")
    if cfg.vectorization != "auto":
        parts.append(f"--vectorization {cfg.vectorization}")
    for key, value in sorted(cfg.extra_hyperparams.items()):
        parts.append(f"--hp {key}={value}")
    return " ".join(parts)


def jsonable_hyperparams(raw: dict[str, Any]) -> dict[str, Any]:
    """The Zoo entry with every value JSON-friendly (objects as their repr)."""
    out: dict[str, Any] = {}
    for key, value in raw.items():
        if isinstance(value, (str, int, float, bool)) or value is None:
            out[key] = value
        elif isinstance(value, dict):
            out[key] = jsonable_hyperparams(value)
        elif isinstance(value, (list, tuple)):
            out[key] = list(value)
        else:
            out[key] = repr(value)
    return out


def run_metadata(
    cfg: TrainConfig,
    entry: ZooEntry,
    steps: int,
    wall_time_s: float,
    parts: list[dict[str, Any]] | None,
    warm_start: dict[str, Any] | None,
) -> dict[str, Any]:
    """The metadata of a model trained ``steps`` env steps in ``wall_time_s`` (``model.json``):
    what it trained with (``hyperparams``: the last part's; ``training_parts``: each start and
    resume, from which timestep, with what it changed; ``warm_start``: the record of a warm
    start, if the run had one) and the model stamp (package version, tables' SHA-256)."""
    transform = None
    if any(w.endswith("IncrementalAction") for w in entry.env_wrappers):
        transform = {"kind": "incremental", "gain": INCREMENT_GAIN}
    return {
        "algo": cfg.algo,
        "env_id": cfg.env_id,
        "env_ids": cfg.env_ids,
        "seed": cfg.seed,
        "timesteps": steps,
        "wall_time_s": round(wall_time_s, 1),
        "command": train_command(cfg, steps),
        "control_dt_s": float(entry.env_kwargs.get("control_dt_s", DEFAULT_CONTROL_DT_S)),
        "env_kwargs": entry.env_kwargs,
        "normalize": entry.normalize,
        "action_transform": transform,
        "env_wrappers": entry.env_wrappers,
        "n_envs": entry.n_envs,
        "hyperparams": jsonable_hyperparams(entry.raw),
        "training_parts": parts or [],
        "warm_start": warm_start,
        "library_versions": library_versions(),
        **model_stamp(),
        "finished_unix_time": int(time.time()),
        "config": cfg.to_dict(),
    }


def expert_label(warm_start: dict[str, Any]) -> str:
    """The expert a warm start cloned, as the leaderboard names it: ``nmpc``, or with its
    settings, ``nmpc (sigma_altitude_ft=50, sigma_velocity_fps=2)``."""
    kwargs = warm_start.get("expert_kwargs") or {}
    settings = ", ".join(
        f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in kwargs.items()
    )
    return f"{warm_start['expert']} ({settings})" if settings else str(warm_start["expert"])
