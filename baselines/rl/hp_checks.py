"""Checks of a hyperparameter entry before any training work: names, types and ranges.

An entry comes from an RL Zoo YAML file and ``--hp`` overrides. After
``baselines.rl.zoo.split_entry`` every remaining key must be an argument of the algorithm's
constructor (``inspect.signature``); a key whose constructor default is a number must be a finite
number (an integral float such as ``1e6`` for an integer argument is converted), and the arguments
with a meaningful range are checked against it (``0 <= gamma <= 1``, ``buffer_size >= 1``, ...).
Learning rates and clip ranges may also be schedules (callables, the Zoo's ``lin_<value>``).
"""

from __future__ import annotations

import inspect
import math
from typing import Any

#: name -> (lowest, highest, whether the lowest is excluded); None for no bound.
RANGES: dict[str, tuple[float | None, float | None, bool]] = {
    "learning_rate": (0.0, None, True),
    "gamma": (0.0, 1.0, False),
    "gae_lambda": (0.0, 1.0, False),
    "tau": (0.0, 1.0, False),
    "buffer_size": (1, None, False),
    "batch_size": (1, None, False),
    "n_steps": (1, None, False),
    "n_epochs": (1, None, False),
    "learning_starts": (0, None, False),
    "policy_delay": (1, None, False),
    "gradient_steps": (1, None, False),
    "target_update_interval": (1, None, False),
    "clip_range": (0.0, None, True),
    "max_grad_norm": (0.0, None, True),
    "vf_coef": (0.0, None, False),
    "ent_coef": (0.0, None, False),
    "target_policy_noise": (0.0, None, False),
    "target_noise_clip": (0.0, None, False),
}
#: Constructor arguments the run itself sets, and the option that sets them.
RESERVED = {
    "seed": "--seed",
    "device": "TrainConfig.device",
    "tensorboard_log": "--no-tensorboard (logs go to the run folder)",
    "verbose": "--verbose",
}
#: Arguments that may be a schedule (a callable of the remaining progress) instead of a number.
SCHEDULES = ("learning_rate", "clip_range", "clip_range_vf")
#: Arguments that may be a string instead of a number (SAC's ``ent_coef="auto"``, ``"auto_0.1"``).
STRING_OK = ("ent_coef", "target_entropy")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def constructor_defaults(cls: type) -> dict[str, Any]:
    """The constructor's keyword arguments (not ``self``/``env``) and their defaults."""
    params = inspect.signature(cls).parameters
    return {
        name: p.default
        for name, p in params.items()
        if name not in ("self", "env") and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    }


def check_algo_kwargs(algo: str, cls: type, kwargs: dict[str, Any]) -> dict[str, Any]:
    """Check the constructor arguments of ``cls`` (``algo`` names it in messages).

    Returns:
        ``kwargs`` with integral floats converted for integer arguments.

    Raises:
        ValueError: an unknown name, a wrong type, NaN/infinity, or a value out of range, naming
            the hyperparameter and what is allowed.
    """
    defaults = {k: v for k, v in constructor_defaults(cls).items() if not k.startswith("_")}
    for name, option in RESERVED.items():
        defaults.pop(name, None)
        if name in kwargs:
            raise ValueError(f"hyperparameter {name} is set by the run; use {option}")
    unknown = sorted(set(kwargs) - set(defaults))
    if unknown:
        raise ValueError(
            f"unknown hyperparameter {unknown[0]!r} for {algo}; allowed: "
            f"{', '.join(sorted(defaults))} (and the RL Zoo keys n_envs, n_timesteps, normalize, "
            "env_kwargs, env_wrapper, monitor_kwargs, callback, noise_type, noise_std)"
        )
    out = dict(kwargs)
    for name, value in kwargs.items():
        default = defaults[name]
        if name in SCHEDULES and callable(value):
            continue
        if name in STRING_OK and isinstance(value, str):
            continue
        numeric = _is_number(default) or name in RANGES
        if name == "train_freq" and isinstance(value, (list, tuple)):
            continue
        if not numeric:
            if name.endswith("_kwargs") and value is not None and not isinstance(value, dict):
                raise ValueError(
                    f"hyperparameter {name} must be a mapping such as dict(net_arch=[64, 64]); "
                    f"got {value!r}"
                )
            continue
        if not _is_number(value):
            raise ValueError(f"hyperparameter {name} must be a number; got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"hyperparameter {name} must be finite; got {value!r}")
        if isinstance(default, int) and not isinstance(default, bool) and isinstance(value, float):
            if not value.is_integer():
                raise ValueError(f"hyperparameter {name} must be an integer; got {value!r}")
            out[name] = value = int(value)
        low, high, open_low = RANGES.get(name, (None, None, False))
        too_low = low is not None and (value <= low if open_low else value < low)
        too_high = high is not None and value > high
        if name == "gradient_steps" and value == -1:
            continue
        if too_low or too_high:
            left = "(" if open_low else "["
            right = "]" if high is not None else ")"
            hi = f"{high:g}" if high is not None else "inf"
            raise ValueError(
                f"hyperparameter {name} must be within {left}{low:g}, {hi}{right}; got {value!r}"
            )
    return out
