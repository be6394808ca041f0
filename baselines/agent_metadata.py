"""The metadata an SB3 agent flies by, checked when it is loaded.

``NAME.json`` beside ``NAME.zip`` (``model.json`` as ``baselines.rl.train`` writes it) says how
the agent acts: the control interval it was trained at (``control_dt_s``) and the map from the
network's output to the env's action (``action_transform``). Without them an agent flies at the
env's 0.02 s with absolute actions, which for an agent trained at 0.1 s on incremental actions is
another controller; so both keys are required and every key read is checked (type, range, known
env ids), each refusal one line naming the value and what is allowed.

The model stamp (``tables_sha256``, ``lucontrol_version``) is not a refusal: an agent from other
tables still flies, with ``lucontrol_env.model.provenance.warn_if_other_model``'s one-line
warning naming both.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

from lucontrol_env.tasks.catalog import ENV_IDS, incremental_env_id

#: Keys an agent's metadata must give: how it acts.
REQUIRED = ("control_dt_s", "action_transform")
#: Algorithms whose models SB3 saves this way.
ALGOS = ("ppo", "sac", "td3", "a2c", "ddpg")
#: The largest increment gain (as the ``Lu...Incremental-v0`` envs allow).
MAX_INCREMENT_GAIN = 2.0
_SHA256 = re.compile(r"^[0-9a-f]{64}$")
_TRANSFORM_SHAPES = 'null (absolute actions) or {"kind": "incremental", "gain": g} with 0 < g <= 2'


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _known_ids() -> tuple[str, ...]:
    return (*ENV_IDS, *(incremental_env_id(e) for e in ENV_IDS))


def metadata_control_dt_s(meta: Mapping[str, Any]) -> Any:
    """The control interval the metadata gives: ``control_dt_s``, else ``env_kwargs``'."""
    env_kwargs = meta.get("env_kwargs")
    inner = env_kwargs.get("control_dt_s") if isinstance(env_kwargs, Mapping) else None
    return meta.get("control_dt_s", inner)


def _check_control_dt(meta: Mapping[str, Any], where: str) -> None:
    dt = metadata_control_dt_s(meta)
    if dt is not None and not (_is_number(dt) and 0 < float(dt) <= 1):
        raise ValueError(f"{where}: control_dt_s in its metadata must be in (0, 1] s; got {dt!r}")


def _check_transform(meta: Mapping[str, Any], where: str) -> None:
    if "action_transform" not in meta:
        return  # reported with the other required keys
    transform = meta["action_transform"]
    if transform is None:
        wrappers = meta.get("env_wrappers") or []
        if isinstance(wrappers, list) and any(
            str(w).endswith("IncrementalAction") for w in wrappers
        ):
            raise ValueError(
                f"{where}: action_transform is null but the agent was trained behind "
                'IncrementalAction (env_wrappers): set it to {"kind": "incremental", "gain": g} '
                "with the gain it was trained with"
            )
        return
    if not isinstance(transform, Mapping) or transform.get("kind") != "incremental":
        raise ValueError(
            f"{where}: unknown action_transform {transform!r} in its metadata; allowed: "
            f"{_TRANSFORM_SHAPES}"
        )
    extra = sorted(set(transform) - {"kind", "gain"})
    if extra:
        raise ValueError(
            f"{where}: action_transform has unknown keys {extra}; allowed: {_TRANSFORM_SHAPES}"
        )
    gain: Any = transform.get("gain")
    if not _is_number(gain):
        raise ValueError(f"{where}: action_transform gain must be a number; got {gain!r}")
    if not 0 < float(gain) <= MAX_INCREMENT_GAIN:
        raise ValueError(
            f"{where}: action_transform gain must be within (0, {MAX_INCREMENT_GAIN:g}]; got {gain!r}"
        )


def _check_env_ids(meta: Mapping[str, Any], where: str) -> None:
    known = _known_ids()
    ids: list[Any] = []
    env_id = meta.get("env_id")
    if env_id is not None:
        if not isinstance(env_id, str):
            raise ValueError(f"{where}: env_id must be a LuControl env id; got {env_id!r}")
        ids += [e.strip() for e in env_id.split(",")]
    env_ids = meta.get("env_ids")
    if env_ids is not None:
        if not isinstance(env_ids, list) or not env_ids:
            raise ValueError(
                f"{where}: env_ids must be a list of LuControl env ids; got {env_ids!r}"
            )
        ids += env_ids
    for e in ids:
        if e not in known:
            raise ValueError(
                f"{where}: env_id {e!r} in its metadata is not a LuControl env; allowed: "
                f"{', '.join(ENV_IDS)}"
            )


def _check_types(meta: Mapping[str, Any], where: str) -> None:
    algo = meta.get("algo")
    if algo is not None and (not isinstance(algo, str) or algo.lower() not in ALGOS):
        raise ValueError(f"{where}: algo {algo!r} in its metadata; allowed: {', '.join(ALGOS)}")
    normalize = meta.get("normalize")
    if normalize is not None and not isinstance(normalize, (bool, Mapping)):
        raise ValueError(
            f"{where}: normalize must be null (no VecNormalize) or a mapping of VecNormalize "
            f"arguments; got {normalize!r}"
        )
    for key in ("env_kwargs", "sb3_env"):
        value = meta.get(key)
        if value is not None and not isinstance(value, Mapping):
            raise ValueError(f"{where}: {key} must be a mapping; got {value!r}")
    for key in ("seed", "timesteps", "n_envs"):
        value = meta.get(key)
        if value is not None and not (isinstance(value, int) and not isinstance(value, bool)):
            raise ValueError(f"{where}: {key} must be a whole number; got {value!r}")
        if isinstance(value, int) and value < 0:
            raise ValueError(f"{where}: {key} must be >= 0; got {value!r}")
    sha = meta.get("tables_sha256")
    if sha is not None and not (isinstance(sha, str) and _SHA256.match(sha)):
        raise ValueError(f"{where}: tables_sha256 must be 64 hexadecimal digits; got {sha!r}")
    version = meta.get("lucontrol_version")
    if version is not None and not (isinstance(version, str) and version.strip()):
        raise ValueError(f"{where}: lucontrol_version must be a version string; got {version!r}")


def check_agent_metadata(meta: Any, where: str) -> dict[str, Any]:
    """Check an agent's metadata; return it as a dict.

    Args:
        meta: The parsed JSON.
        where: What it belongs to, for the messages (the metadata file's path).

    Raises:
        ValueError: a value of the wrong type or out of range, an unknown env id or action map,
            or a missing required key, in one line naming it and what is allowed.
    """
    if not isinstance(meta, Mapping):
        raise ValueError(
            f"{where} must hold a JSON object of metadata (algo, control_dt_s, ...); got a "
            f"JSON {type(meta).__name__}"
        )
    _check_control_dt(meta, where)
    _check_transform(meta, where)
    _check_env_ids(meta, where)
    _check_types(meta, where)
    missing = [k for k in REQUIRED if k not in meta]
    if metadata_control_dt_s(meta) is None:  # absent, null, and not in env_kwargs either
        missing = ["control_dt_s", *(k for k in missing if k != "control_dt_s")]
    elif "control_dt_s" in missing:
        missing.remove("control_dt_s")  # given in env_kwargs
    if missing:
        raise ValueError(
            f"{where}: its metadata lacks {', '.join(missing)} (how the agent acts); add them as "
            "lucontrol train writes them in model.json, e.g. "
            '"control_dt_s": 0.1, "action_transform": null'
        )
    return dict(meta)
