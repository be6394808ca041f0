"""Copy a finished training run into ``baselines/pretrained/`` with its metadata and evaluation.

    lucontrol ship RUN_DIR NAME [--alias A] [--group G]
    lucontrol ship --reevaluate NAME [NAME ...]
    lucontrol ship --family NAME MEMBER [MEMBER ...] [--group G]

writes ``NAME.zip``, ``NAME_vecnormalize.pkl`` (if any), ``NAME_metrics.npz`` (the run's
evaluations, if any: its learning curve) and ``NAME.json``: the run's ``model.json``
(command, seed, timesteps, wall time, library versions, env kwargs, hyperparameters) plus
``name``, ``aliases``, ``group``, ``sb3_env`` (the id and kwargs of the agent's own env, see
``baselines.pretrained.sb3_env``) and ``eval``: the shipped files flown (through
``baselines.sb3_loading.load_sb3_policy``, as users will) on the nominal case of each env it was
trained on and on ``n_mc`` seeded random combined perturbations of it, stamped with the package
version and the tables' SHA-256. ``--reevaluate`` flies shipped agents again on their evaluation
and rewrites only their ``eval``. ``--family`` writes ``NAME.json`` naming shipped agents of one
task each (``tasks``: env id -> agent, from each member's training env id): one entry that flies
each task with its own agent (``baselines.pretrained.family_member``).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from baselines.pretrained import PRETRAINED_DIR, sb3_env
from baselines.rl.metadata import expert_label
from benchmarks.leaderboard.flights import fly_cases
from lucontrol_env.io import atomic_write_text, to_jsonable
from lucontrol_env.model.provenance import model_stamp
from lucontrol_env.tasks.suites import Case, monte_carlo


def evaluate_shipped(zip_path: Path, env_ids: list[str], n_mc: int, seed: int) -> dict[str, Any]:
    """E_max / E_bar of the shipped model: nominal flight and ``n_mc`` Monte-Carlo flights per env."""
    out: dict[str, Any] = {"n_mc": n_mc, "mc_seed": seed, "model": model_stamp()}
    for env_id in env_ids:
        cases = [Case(env_id, "nominal")] + monte_carlo(n_mc, seed, env_id=env_id)
        _, results = fly_cases(str(zip_path), env_id, cases)
        nominal, mc = results[0].metrics, [r.metrics for r in results[1:]]
        e_bar = np.array([m["E_bar_ft"] for m in mc]) if mc else np.zeros(0)
        out[env_id] = {
            "nominal": {
                k: nominal[k] for k in ("E_max_ft", "E_bar_ft", "max_mach_error", "reason")
            },
            "monte_carlo": {
                "E_bar_mean_ft": float(e_bar.mean()) if mc else None,
                "E_bar_p95_ft": float(np.percentile(e_bar, 95)) if mc else None,
                "failed": int(sum(m["crashed"] or m["departed"] for m in mc)),
            },
        }
    return out


def ship_run(
    run_dir: str | Path,
    name: str,
    aliases: tuple[str, ...] = (),
    group: str | None = None,
    n_mc: int = 10,
    seed: int = 123,
    dest: Path = PRETRAINED_DIR,
) -> Path:
    """Copy ``run_dir``'s model into ``dest`` as ``name`` and write its metadata (see module).

    Raises:
        FileNotFoundError: If ``run_dir`` is not a finished run (no ``model.zip`` and
            ``model.json``, which ``lucontrol train`` writes at its end); nothing is written.
    """
    run = Path(run_dir)
    for path in (run / "model.zip", run / "model.json"):
        if not path.is_file():
            raise FileNotFoundError(
                f"{run} is not a finished training run: {path.name} is missing (lucontrol train "
                "writes model.zip and model.json when it ends; a stopped run continues with "
                "lucontrol train ... --resume)"
            )
    meta = json.loads((run / "model.json").read_text())
    dest.mkdir(parents=True, exist_ok=True)
    zip_path = dest / f"{name}.zip"
    shutil.copyfile(run / "model.zip", zip_path)
    stats = run / "model_vecnormalize.pkl"
    if stats.is_file():
        shutil.copyfile(stats, dest / f"{name}_vecnormalize.pkl")
    metrics = run / "eval" / "metrics.npz"  # the learning curve (benchmarks.learning_curves)
    if metrics.is_file():
        shutil.copyfile(metrics, dest / f"{name}_metrics.npz")
    meta.update(name=name, aliases=list(aliases), group=group, run_name=run.name)
    if meta.get("timesteps") and meta.get("wall_time_s"):  # training speed, wall clock
        meta["steps_per_s"] = float(meta["timesteps"]) / float(meta["wall_time_s"])
    meta.pop("config", None)
    meta["sb3_env"] = sb3_env(meta)
    meta_path = dest / f"{name}.json"
    atomic_write_text(meta_path, json.dumps(to_jsonable(meta), indent=2))
    meta["eval"] = evaluate_shipped(zip_path, meta.get("env_ids") or [meta["env_id"]], n_mc, seed)
    atomic_write_text(meta_path, json.dumps(to_jsonable(meta), indent=2))
    return zip_path


def reevaluate_shipped(name: str, dest: Path = PRETRAINED_DIR) -> dict[str, Any]:
    """Fly the shipped agent ``name`` again on its evaluation (the same ``n_mc`` and seed) and
    write the new ``eval`` into its metadata: after a change of the model or of the suites'
    definitions, the shipped numbers are those of today's code. Nothing else changes.

    Raises:
        FileNotFoundError: If ``dest`` has no ``name.json`` and ``name.zip``.
    """
    meta_path, zip_path = dest / f"{name}.json", dest / f"{name}.zip"
    for path in (meta_path, zip_path):
        if not path.is_file():
            raise FileNotFoundError(f"no shipped agent {name!r}: {path} is missing")
    meta = json.loads(meta_path.read_text())
    before = meta.get("eval") or {}
    env_ids = meta.get("env_ids") or [meta["env_id"]]
    evaluation = evaluate_shipped(
        zip_path, env_ids, int(before.get("n_mc", 10)), int(before.get("mc_seed", 123))
    )
    meta["eval"] = evaluation
    atomic_write_text(meta_path, json.dumps(to_jsonable(meta), indent=2))
    return evaluation


def ship_family(
    name: str, members: list[str], group: str | None = None, dest: Path = PRETRAINED_DIR
) -> Path:
    """Write ``dest/name.json``: the family of the shipped agents ``members``, one per env id
    (see the module docstring), with the algorithm, stamp and training budgets of its members,
    and the expert of each member that was warm-started from one (``warm_start_expert``).

    Raises:
        ValueError: If a member is not shipped, was trained on several env ids, or two members
            share an env id, or they differ in algorithm.
    """
    tasks: dict[str, str] = {}
    metas = []
    for member in members:
        path = dest / f"{member}.json"
        if not path.is_file():
            raise ValueError(f"--family member {member!r} is not shipped ({path} is missing)")
        meta = json.loads(path.read_text())
        ids = meta.get("env_ids") or [meta["env_id"]]
        if len(ids) != 1:
            raise ValueError(f"--family member {member!r} was trained on several env ids {ids}")
        if ids[0] in tasks:
            raise ValueError(f"--family members {tasks[ids[0]]!r} and {member!r} share {ids[0]}")
        tasks[ids[0]] = member
        metas.append(meta)
    algos = {m.get("algo") for m in metas}
    if len(algos) != 1:
        raise ValueError(f"--family members differ in algorithm: {sorted(map(str, algos))}")
    family = {
        "name": name,
        "group": group,
        "algo": algos.pop(),
        "tasks": tasks,
        "timesteps": {m["env_id"]: m.get("timesteps") for m in metas},
        "wall_time_s": {m["env_id"]: m.get("wall_time_s") for m in metas},
        "warm_start_expert": {
            m["env_id"]: expert_label(m["warm_start"]) for m in metas if m.get("warm_start")
        },
        **model_stamp(),
    }
    path = dest / f"{name}.json"
    atomic_write_text(path, json.dumps(to_jsonable(family), indent=2))
    return path
