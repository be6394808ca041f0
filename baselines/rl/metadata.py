"""What is recorded beside every trained model: versions, command, budget, env kwargs, results
(the model stamp itself comes from ``lucontrol_env.model.provenance.model_stamp``)."""

from __future__ import annotations

import platform
from importlib import metadata as importlib_metadata
from typing import Any

from baselines.rl.config import TrainConfig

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
