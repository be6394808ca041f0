"""Bookkeeping of ``LuVectorEnv``: per-environment random
generators, Gymnasium-style vector infos and the checks of its own arguments.

Vector infos follow Gymnasium's convention: a key holds an array over the N environments and
``_key`` the bool mask of the environments it is set for; nested dicts nest the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode

from lucontrol_env.tasks.scenarios import Perturbation

_MASK64 = (1 << 64) - 1


class GeneratorStates:
    """N PCG64 generators kept as 45 bytes of state each, used one at a time.

    Environment i's generator is the one ``gym.Env.reset(seed=...)`` would make (Gymnasium's
    ``seeding.np_random``), so draws match a single env seeded the same way; an environment
    never seeded gets a random seed at its first use, as a single env does.
    """

    def __init__(self, n: int) -> None:
        self.words = np.zeros((n, 4), dtype=np.uint64)  # state (hi, lo), increment (hi, lo)
        self.spare = np.zeros(n, dtype=np.uint32)
        self.flags = np.zeros(n, dtype=np.uint8)  # bit 0: seeded, bit 1: has a spare uint32
        self._generator = np.random.Generator(np.random.PCG64(0))

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The per-environment arrays (for memory accounting)."""
        return self.words, self.spare, self.flags

    def load(self, i: int, seed: int | None) -> np.random.Generator:
        """Environment i's generator (reseeded if ``seed`` is given); ``store`` it after use."""
        bg = self._generator.bit_generator
        if seed is not None or not self.flags[i] & 1:
            rng, _ = seeding.np_random(None if seed is None else int(seed))
            bg.state = rng.bit_generator.state
            return self._generator
        w = [int(v) for v in self.words[i]]
        bg.state = {
            "bit_generator": "PCG64",
            "state": {"state": (w[0] << 64) | w[1], "inc": (w[2] << 64) | w[3]},
            "has_uint32": int(self.flags[i] >> 1),
            "uinteger": int(self.spare[i]),
        }
        return self._generator

    def store(self, i: int) -> None:
        """Keep the state of the generator last loaded as environment i's."""
        st = self._generator.bit_generator.state
        s, inc = st["state"]["state"], st["state"]["inc"]
        self.words[i] = (s >> 64, s & _MASK64, inc >> 64, inc & _MASK64)
        self.spare[i] = st["uinteger"]
        self.flags[i] = 1 | (int(st["has_uint32"]) << 1)


def _mask(n: int, index: np.ndarray) -> np.ndarray:
    mask = np.zeros(n, dtype=bool)
    mask[index] = True
    return mask


def _filled(n: int, like: Any) -> np.ndarray:
    """An array of n entries for info values of the type of ``like`` (Gymnasium's defaults)."""
    if isinstance(like, bool):
        return np.zeros(n, dtype=bool)
    if isinstance(like, int):
        return np.zeros(n, dtype=np.int64)
    if isinstance(like, float):
        return np.zeros(n)
    return np.full(n, None, dtype=object)


def episode_infos(n: int, ended: np.ndarray, summaries: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """``episode_metrics`` and ``termination_reason`` of the environments ``ended``.

    Args:
        n: Number of environments.
        ended: Indices of the environments that ended.
        summaries: Their single-env ``episode_metrics`` dicts, in the order of ``ended``.
    """
    mask = _mask(n, ended)
    metrics: dict[str, Any] = {}
    one = int(ended[0]) if len(summaries) == 1 else None  # the usual case: a scalar store each
    for key, first in summaries[0].items():
        values = _filled(n, first)
        if one is None:
            values[ended] = [s[key] for s in summaries]
        else:
            values[one] = first
        metrics[key] = values
        metrics[f"_{key}"] = mask
    reason = np.full(n, None, dtype=object)
    reason[ended] = [s["reason"] for s in summaries]
    return {
        "episode_metrics": metrics,
        "_episode_metrics": mask,
        "termination_reason": reason,
        "_termination_reason": mask,
    }


_PERTURBATION_FIELDS = tuple(Perturbation.__dataclass_fields__)


def reset_infos(
    n: int,
    index: np.ndarray,
    perturbations: Sequence[Perturbation] | Perturbation,
    wind_names: Sequence[str],
    scales: np.ndarray,
) -> dict[str, Any]:
    """``perturbation``, ``wind`` and ``aero_scale`` of the environments ``index`` just reset.

    Args:
        n: Number of environments.
        index: The environments reset.
        perturbations: One perturbation each, or one for all.
        wind_names: Their wind names.
        scales: Their aero scales (len(index), 3).
    """
    mask = _mask(n, index)
    pert: dict[str, Any] = {}
    if isinstance(perturbations, Perturbation):  # one for all: a scalar per field
        for key in _PERTURBATION_FIELDS:
            values = np.zeros(n)
            values[index] = getattr(perturbations, key)
            pert[key] = values
            pert[f"_{key}"] = mask
    else:
        table = np.zeros((len(_PERTURBATION_FIELDS), n))
        table[:, index] = [[getattr(p, key) for p in perturbations] for key in _PERTURBATION_FIELDS]
        for key, values in zip(_PERTURBATION_FIELDS, table, strict=True):
            pert[key] = values
            pert[f"_{key}"] = mask
    wind = np.full(n, None, dtype=object)
    wind[index] = list(wind_names)
    scale = np.zeros((n, 3))
    scale[index] = scales
    return {
        "perturbation": pert,
        "_perturbation": mask,
        "wind": wind,
        "_wind": mask,
        "aero_scale": scale,
        "_aero_scale": mask,
    }


def autoreset_mode_of(value: Any) -> AutoresetMode:
    """An ``AutoresetMode`` from itself, its value (``"SameStep"``) or its name (``"SAME_STEP"``,
    ``"same_step"``). TorchRL's ``GymWrapper`` takes ``SAME_STEP`` or ``DISABLED`` (preferred)."""
    if isinstance(value, AutoresetMode):
        return value
    for mode in AutoresetMode:
        if isinstance(value, str) and value.replace("_", "").lower() == mode.value.lower():
            return mode
    allowed = [m.value for m in AutoresetMode]
    raise ValueError(
        f"autoreset_mode must be one of {allowed} (or AutoresetMode.NEXT_STEP, ...); got {value!r}"
    )


def episode_step_count(max_episode_steps: Any, reference_steps: int) -> int:
    """The truncation step count: ``max_episode_steps`` (a positive int), at most the reference's."""
    if max_episode_steps is None:
        return int(reference_steps)
    if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer)):
        raise ValueError(f"max_episode_steps must be a positive integer; got {max_episode_steps!r}")
    if max_episode_steps < 1:
        raise ValueError(f"max_episode_steps must be a positive integer; got {max_episode_steps!r}")
    return int(min(max_episode_steps, reference_steps))
