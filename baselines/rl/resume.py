"""What a resumed run may change, and the record of what each part of a run trained with.

A run folder holds ``hyperparams.json``: one part per start (the fresh start, then every
resume), each with the timestep it started from, the hyperparameters it trained with (the Zoo
entry with its overrides, as in ``model.json``) and what it changed. A resume compares its own
entry (the hyperparameter file and its ``--hp``) with the last part's: the hyperparameters the
algorithm only reads while it trains (``RESUMABLE``: learning rate, epochs, batch size, ...)
are applied to the loaded model and recorded; any other difference (the network, ``n_steps``,
``n_envs``, the env, the normalisation, ...) is refused in one line, since the checkpoint cannot
take it.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from baselines.rl.config import TrainConfig
from baselines.rl.metadata import jsonable_hyperparams
from baselines.rl.zoo import ZooEntry
from lucontrol_env.io import atomic_write_text, to_jsonable

HYPERPARAMS_FILE = "hyperparams.json"
#: The budget, not a hyperparameter of the model: a resume may always change it.
BUDGET_KEYS = ("n_timesteps",)
_COMMON = ("learning_rate", "batch_size")
_OFF_POLICY = ("tau", "gradient_steps", "train_freq", "learning_starts", "target_update_interval")
#: algo -> the hyperparameters a resume applies to the loaded model (read only while training).
#: ``gamma`` is not among them: the VecNormalize return statistics resumed with the model
#: were accumulated with the run's discount.
RESUMABLE: dict[str, tuple[str, ...]] = {
    "ppo": (
        *_COMMON, "n_epochs", "clip_range", "clip_range_vf", "ent_coef", "vf_coef",
        "max_grad_norm", "target_kl", "gae_lambda", "normalize_advantage",
    ),
    "sac": (*_COMMON, *_OFF_POLICY, "noise_type", "noise_std"),
    "td3": (
        *_COMMON, *_OFF_POLICY, "policy_delay", "target_policy_noise", "target_noise_clip",
        "noise_type", "noise_std",
    ),
}  # fmt: skip


def entry_hyperparams(entry: ZooEntry) -> dict[str, Any]:
    """The hyperparameters a run trains with, JSON-friendly, without the budget."""
    raw = {**jsonable_hyperparams(entry.raw), "n_envs": entry.n_envs}
    # Through JSON, so it compares equal to the record read back from hyperparams.json.
    return json.loads(
        json.dumps(to_jsonable({k: v for k, v in raw.items() if k not in BUDGET_KEYS}))
    )


def read_parts(run_dir: Path) -> list[dict[str, Any]]:
    """The parts recorded in ``run_dir/hyperparams.json`` (empty if the file is absent).

    Raises:
        ValueError: the file is not the record this module writes.
    """
    path = run_dir / HYPERPARAMS_FILE
    if not path.is_file():
        return []
    try:
        parts = json.loads(path.read_text()).get("parts")
    except (json.JSONDecodeError, UnicodeDecodeError, AttributeError):
        parts = None
    if not isinstance(parts, list) or not all(isinstance(p, dict) for p in parts):
        raise ValueError(f"{path} is not a record of the run's hyperparameters (corrupt?)")
    return parts


def changes(before: Mapping[str, Any], after: Mapping[str, Any]) -> dict[str, list[Any]]:
    """``key -> [before, after]`` for every key whose value differs (absent is ``None``)."""
    keys = sorted(set(before) | set(after))
    return {k: [before.get(k), after.get(k)] for k in keys if before.get(k) != after.get(k)}


def check_resume_changes(algo: str, run_name: str, changed: Mapping[str, list[Any]]) -> list[str]:
    """The changed keys a resume applies; refuses any it cannot.

    Raises:
        ValueError: naming every key that may not change on resume, its two values, and the
            keys that may.
    """
    allowed = RESUMABLE[algo]
    refused = [k for k in changed if k not in allowed]
    if refused:
        listed = ", ".join(f"{k} ({changed[k][0]!r} -> {changed[k][1]!r})" for k in refused)
        raise ValueError(
            f"resuming {run_name}: {listed} differ from what the run trained with; on resume only "
            f"{', '.join(allowed)} may change (start a new run to change the others)"
        )
    return list(changed)


def record_part(
    run_dir: Path,
    parts: list[dict[str, Any]],
    from_timesteps: int,
    hyperparams: Mapping[str, Any],
    changed: Mapping[str, list[Any]],
) -> list[dict[str, Any]]:
    """Append this part to ``parts``, write ``hyperparams.json`` atomically, return the parts."""
    part = {
        "from_timesteps": int(from_timesteps),
        "hyperparams": dict(hyperparams),
        "changed": {k: {"from": v[0], "to": v[1]} for k, v in changed.items()},
    }
    out = [*parts, part]
    atomic_write_text(
        run_dir / HYPERPARAMS_FILE, json.dumps(to_jsonable({"parts": out}), indent=2) + "\n"
    )
    return out


def recorded_hyperparams(
    run_dir: Path,
    parts: list[dict[str, Any]],
    from_config: Callable[[TrainConfig], dict[str, Any]],
) -> dict[str, Any]:
    """What the run trained with last: its ``hyperparams.json``, or for a run that predates it,
    ``from_config`` of the ``TrainConfig`` its ``config.json`` holds.

    Raises:
        ValueError: neither file tells.
    """
    if parts:
        return dict(parts[-1]["hyperparams"])
    try:
        saved = json.loads((run_dir / "config.json").read_text())
        names = {f.name for f in dataclasses.fields(TrainConfig)}
        return from_config(TrainConfig(**{k: v for k, v in saved.items() if k in names}))
    except (OSError, ValueError, TypeError, AttributeError) as exc:
        raise ValueError(
            f"cannot tell what run {run_dir.name} trained with (no {HYPERPARAMS_FILE}, and its "
            f"config.json does not say: {exc}); start a new run"
        ) from None
