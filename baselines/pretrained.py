"""The shipped pretrained agents (registered in ``baselines.registry.POLICIES``).

Every ``baselines/pretrained/<name>.zip`` with a metadata file ``<name>.json`` (and, if it was
trained with VecNormalize, ``<name>_vecnormalize.pkl``) registers ``<name>``; the metadata's
``aliases`` register further names for the same model (e.g. ``ppo-climb`` for seed 0 of a group
``ppo-climb-s0``, ``-s1``, ``-s2``). Each policy flies at the control interval it was trained at
(``policy.control_dt_s``, from the metadata); build the env with it::

    from baselines.registry import make_policy
    policy = make_policy("ppo-climb", "LuClimb-v0")
    env = gym.make("LuClimb-v0", control_dt_s=policy.control_dt_s)

The same files load the Stable-Baselines3 way: the metadata's ``sb3_env`` (``sb3_env``) is the
registered id and keyword arguments of the agent's own env (the ``Lu...Incremental-v0`` variant
with the agent's gain for agents trained on incremental actions, and its control interval)::

    import json
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    meta = json.load(open("baselines/pretrained/ppo-climb-s0.json"))
    venv = make_vec_env(meta["sb3_env"]["env_id"], env_kwargs=meta["sb3_env"]["env_kwargs"])
    venv = VecNormalize.load("baselines/pretrained/ppo-climb-s0_vecnormalize.pkl", venv)
    venv.training, venv.norm_reward = False, False
    model = PPO.load("baselines/pretrained/ppo-climb-s0.zip")
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

from baselines.sb3_loading import SB3Policy, load_sb3_policy
from lucontrol_env.tasks.catalog import incremental_env_id

PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"


def sb3_env(meta: dict[str, Any], env_id: str | None = None) -> dict[str, Any]:
    """The env an agent acts in, from its metadata: ``{"env_id": ..., "env_kwargs": ...}`` for
    ``gym.make`` / SB3's ``make_vec_env``.

    An agent trained behind the incremental action map (``action_transform: {"kind":
    "incremental", "gain": g}``) acts in ``<Name>Incremental-v0`` with ``increment_gain = g``;
    every agent flies at its own control interval (``control_dt_s``). Training-only arguments
    (randomisation, the training reward) are not part of it.

    Args:
        meta: The metadata JSON beside the model.
        env_id: The plain env id (default: the one it was trained on, the first of
            ``meta["env_ids"]`` for an agent trained on several).
    """
    base = env_id or (meta.get("env_ids") or [meta["env_id"]])[0]
    kwargs: dict[str, Any] = {}
    dt = meta.get("control_dt_s", (meta.get("env_kwargs") or {}).get("control_dt_s"))
    if dt is not None:
        kwargs["control_dt_s"] = float(dt)
    transform = meta.get("action_transform")
    if transform:
        if transform.get("kind") != "incremental":
            raise ValueError(f"unknown action_transform {transform!r} in the metadata")
        kwargs["increment_gain"] = float(transform["gain"])
        base = incremental_env_id(base)
    return {"env_id": base, "env_kwargs": kwargs}


@lru_cache(maxsize=1)
def _catalogue() -> dict[str, dict[str, Any]]:
    """name (and alias) -> metadata with ``path``; models without a zip are skipped, except the
    agents of one task each that a ``tasks`` file groups (see ``family_member``)."""
    out: dict[str, dict[str, Any]] = {}
    for meta_path in sorted(PRETRAINED_DIR.glob("*.json")):
        zip_path = meta_path.with_suffix(".zip")
        meta = json.loads(meta_path.read_text())
        name = meta.get("name", meta_path.stem)
        if "tasks" in meta:  # one agent per env id (the files of the members name them)
            out[name] = {**meta, "name": name, "env_ids": list(meta["tasks"]), "alias_of": None}
            continue
        if not zip_path.is_file():
            continue
        stats = zip_path.with_name(zip_path.stem + "_vecnormalize.pkl")
        entry = {
            **meta,
            "name": name,
            "path": str(zip_path),
            "vecnormalize": str(stats) if stats.is_file() else None,
            "sb3_env": meta.get("sb3_env") or sb3_env(meta),
            "alias_of": None,
        }
        out[name] = entry
        for alias in meta.get("aliases", []):
            out[alias] = {**entry, "alias_of": name}
    return out


def pretrained_names(include_aliases: bool = False) -> list[str]:
    """Names of the shipped models (each once unless ``include_aliases``; not the families)."""
    cat = _catalogue()
    return sorted(
        n for n, m in cat.items() if "path" in m and (include_aliases or m["alias_of"] is None)
    )


def group_members(name: str) -> list[str]:
    """The shipped agents of the seed group ``name`` (sorted; empty if ``name`` is no group or is
    itself a shipped agent)."""
    if pretrained_info(name) is not None:
        return []
    return [n for n in pretrained_names() if (pretrained_info(n) or {}).get("group") == name]


def family_names() -> list[str]:
    """Names of the shipped families (one agent per task; see ``family_member``)."""
    return sorted(n for n, m in _catalogue().items() if "tasks" in m)


def entry_names() -> list[str]:
    """The shipped agents as leaderboard entries: each family once, and each model that is
    neither a family's member nor in the seed group of one (a seed of a task whose other tasks'
    agents are not shipped), without aliases."""
    cat = _catalogue()
    members = {m for f in family_names() for m in cat[f]["tasks"].values()}
    groups = {cat[m].get("group") for m in members if m in cat} - {None}
    return sorted(
        family_names()
        + [n for n in pretrained_names() if n not in members and cat[n].get("group") not in groups]
    )


def family_member(name: str, env_id: str) -> str:
    """The member of the family ``name`` (one agent per task, its metadata's ``tasks``: env id ->
    agent) that flies ``env_id``.

    Raises:
        ValueError: If the family has no agent for ``env_id`` (naming the ids it has).
    """
    tasks = _catalogue()[name]["tasks"]
    if env_id not in tasks:
        raise ValueError(
            f"{name} is one agent per task, trained for {', '.join(tasks)}; none for {env_id}"
        )
    return str(tasks[env_id])


def pretrained_info(name: str) -> dict[str, Any] | None:
    """The metadata of a shipped agent (``None`` if ``name`` is not one)."""
    return _catalogue().get(name)


def load_pretrained(name: str, env_id: str | None = None) -> SB3Policy:
    """Load a shipped agent as an ``baselines.sb3_loading.SB3Policy`` (of a family: its member
    for ``env_id``).

    Raises:
        ValueError: If ``name`` is not a shipped agent, or a family without an agent for ``env_id``.
    """
    meta = pretrained_info(name)
    if meta is None:
        raise ValueError(
            f"no pretrained agent {name!r}; shipped: {', '.join(pretrained_names(True)) or 'none'}"
        )
    if "tasks" in meta:
        return load_pretrained(family_member(name, env_id or ""), env_id)
    return load_sb3_policy(meta["path"])
