"""Training sweeps: algorithms x seeds (x a hyperparameter grid) of ``lucontrol train``, as Ray
Tune trials (or one after another on this machine), scored on the leaderboard's suites.

Each trial is one ``baselines.rl.train.train`` run, unchanged: its run directory
``<out>/runs/<env>__<algo>__<seed>[__<grid tag>]`` holds the checkpoints, TensorBoard logs,
``model.zip`` and ``model.json`` exactly as ``lucontrol train`` writes them. Tune keeps the
sweep's own state under ``<out>/tune``; after a crash (or a killed driver) ``resume`` restores
it: trials that finished are not run again, and an unfinished trial continues its run from the
run's last complete checkpoint (``lucontrol train --resume``).

When every trial has finished, each model is flown through the chosen leaderboard suites and the
seeds of one algorithm (and grid point) are aggregated by the leaderboard's own seed statistics
(``benchmarks.leaderboard.scoring.seed_groups``); everything goes to ``<out>/sweep.json``.
"""

from __future__ import annotations

import json
import re
from dataclasses import asdict, dataclass, field
from itertools import product
from pathlib import Path
from typing import Any

from baselines.rl.config import ALGOS, TrainConfig
from benchmarks.distributed import ray_leaderboard, ray_session
from benchmarks.leaderboard.config import SUITE_ORDER, LeaderboardConfig
from benchmarks.leaderboard.report import public
from benchmarks.leaderboard.runner import run_leaderboard
from benchmarks.leaderboard.scoring import seed_groups
from lucontrol_env.io import atomic_write_text

#: Sweep state directory (Tune's experiment) under the output directory.
TUNE_DIR = "tune"
RUNS_DIR = "runs"
RESULT_FILE = "sweep.json"


def parse_seeds(text: str) -> tuple[int, ...]:
    """``"0-9"`` (inclusive range), ``"0,3,7"`` or a mix (``"0-2,5"``) as sorted distinct seeds.

    Raises:
        ValueError: Anything else, or an empty or descending range.
    """
    seeds: set[int] = set()
    for part in text.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m:
            raise ValueError(f"seeds must look like 0-9 or 0,3,7; got {text!r}")
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        if hi < lo:
            raise ValueError(f"seed range {part.strip()!r} is descending")
        seeds.update(range(lo, hi + 1))
    return tuple(sorted(seeds))


def _tag(grid_point: dict[str, Any]) -> str:
    """Run-name suffix of a grid point: ``key-value`` pairs, characters a run name allows."""
    parts = [f"{k}-{v}" for k, v in sorted(grid_point.items())]
    return re.sub(r"[^A-Za-z0-9_.,-]", "", "_".join(parts))


@dataclass(frozen=True)
class SweepConfig:
    """What to train and how to score it.

    Attributes:
        algos: SB3 algorithms (``ppo``, ``sac``, ``td3``).
        seeds: Training seeds.
        env_id: The env to train on.
        timesteps: Environment steps per trial (``None``: the hyperparameter file's).
        hp: Overrides of the hyperparameter file (as ``lucontrol train --hp``): ``key`` for every
            trial, ``<algo>:key`` for that algorithm's trials only (``sac:learning_starts``).
        grid: Hyperparameters to sweep: name -> list of values (the trials are the product).
        out_dir: Output directory (runs, Tune state, ``sweep.json``).
        checkpoint_freq: Checkpoint every this many steps (as ``lucontrol train``).
        eval_freq: Evaluate every this many steps during training (0: never).
        n_envs: Override of the file's ``n_envs``.
        cpus_per_trial: CPUs (and torch threads) each trial is given.
        eval_suites: Leaderboard suites the finished models are flown through.
        eval_mc_n: Monte-Carlo cases of the ``monte_carlo`` suite.
        eval_max_cases: Only the first cases of each suite (quick runs).
    """

    algos: tuple[str, ...]
    seeds: tuple[int, ...]
    env_id: str = "LuClimb-v0"
    timesteps: int | None = None
    hp: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list[Any]] = field(default_factory=dict)
    out_dir: str = "runs/sweep"
    checkpoint_freq: int = 20_000
    eval_freq: int = 0
    n_envs: int | None = None
    cpus_per_trial: int = 1
    eval_suites: tuple[str, ...] = ("table1", "monte_carlo")
    eval_mc_n: int = 20
    eval_max_cases: int | None = None

    def __post_init__(self) -> None:
        if not self.algos or any(a not in ALGOS for a in self.algos):
            raise ValueError(f"algos must be among {', '.join(ALGOS)}; got {list(self.algos)}")
        if len(set(self.algos)) != len(self.algos):
            raise ValueError(f"duplicate algos in {list(self.algos)}")
        if not self.seeds:
            raise ValueError("no seeds")
        if self.timesteps is not None and self.timesteps < 1:
            raise ValueError(f"timesteps must be positive; got {self.timesteps}")
        if self.cpus_per_trial < 1:
            raise ValueError(f"cpus_per_trial must be >= 1; got {self.cpus_per_trial}")
        bad = [s for s in self.eval_suites if s not in SUITE_ORDER]
        if bad:
            raise ValueError(f"unknown suites {bad}; allowed: {', '.join(SUITE_ORDER)}")
        unknown = {k.partition(":")[0] for k in self.hp if ":" in k} - set(self.algos)
        if unknown:
            raise ValueError(
                f"--hp names algorithms not in the sweep: {', '.join(sorted(unknown))}"
            )
        for k, v in self.grid.items():
            if not isinstance(v, list) or not v:
                raise ValueError(f"grid {k}: needs a non-empty list of values; got {v!r}")

    def trials(self) -> list[dict[str, Any]]:
        """Every trial's ``algo``, ``seed`` and ``grid`` point, in a fixed order."""
        keys = sorted(self.grid)
        points = [
            dict(zip(keys, vals, strict=True)) for vals in product(*(self.grid[k] for k in keys))
        ]
        return [
            {"algo": a, "seed": s, "grid": g}
            for a, g, s in product(self.algos, points or [{}], self.seeds)
        ]

    def hyperparams(self, algo: str) -> dict[str, Any]:
        """The overrides for ``algo``: every plain ``key`` and every ``<algo>:key`` of ``hp``."""
        out = {k: v for k, v in self.hp.items() if ":" not in k}
        for k, v in self.hp.items():
            prefix, _, name = k.partition(":")
            if name and prefix == algo:
                out[name] = v
        return out

    def run_name(self, trial: dict[str, Any]) -> str:
        """``<env>__<algo>__<seed>`` plus ``__<grid tag>`` when the sweep has a grid."""
        name = f"{self.env_id}__{trial['algo']}__{trial['seed']}"
        return f"{name}__{_tag(trial['grid'])}" if trial["grid"] else name

    def group(self, trial: dict[str, Any]) -> str:
        """The seed group of a trial: its algorithm and grid point."""
        return f"{trial['algo']}__{_tag(trial['grid'])}" if trial["grid"] else trial["algo"]


def train_trial(cfg: SweepConfig, trial: dict[str, Any]) -> dict[str, Any]:
    """One trial: ``lucontrol train`` into its own run directory, continued from the run's last
    checkpoint if it has one; a run that finished (its ``model.json`` exists) is left as it is."""
    from baselines.rl.train import train

    runs = Path(cfg.out_dir).resolve() / RUNS_DIR
    name = cfg.run_name(trial)
    finished = runs / name / "model.json"
    if finished.is_file():
        # Written only at the end of a run: the trial finished (perhaps after the sweep's own
        # state was last saved, so the sweep may ask for it again); it is not trained again.
        meta = json.loads(finished.read_text())
        return {
            "run_name": name, "resumed": True, "timesteps": meta["timesteps"],
            "wall_time_s": meta["wall_time_s"], "model_path": str(runs / name / "model.zip"),
        }  # fmt: skip
    resume = (runs / name / "checkpoints" / "latest.json").exists()
    tc = TrainConfig(
        algo=trial["algo"],
        env_id=cfg.env_id,
        total_timesteps=cfg.timesteps,
        seed=int(trial["seed"]),
        out_dir=str(runs),
        run_name=name,
        resume=resume,
        n_envs=cfg.n_envs,
        checkpoint_freq=cfg.checkpoint_freq,
        eval_freq=cfg.eval_freq,
        progress_bar=False,
        torch_threads=cfg.cpus_per_trial,
        extra_hyperparams={**cfg.hyperparams(trial["algo"]), **trial["grid"]},
    )
    r = train(tc)
    return {
        "run_name": name,
        "resumed": resume,
        "timesteps": r.timesteps,
        "wall_time_s": r.wall_time_s,
        "model_path": str(r.model_path),
    }


def _tune_trial(config: dict[str, Any]) -> None:
    """Tune function trainable: one ``train_trial``, reported once at its end."""
    from ray import tune

    cfg = SweepConfig(**config["sweep"])
    tune.report(train_trial(cfg, config["trial"]))


def _sweep_dict(cfg: SweepConfig) -> dict[str, Any]:
    d = asdict(cfg)
    d["algos"], d["seeds"], d["eval_suites"] = (
        list(cfg.algos),
        list(cfg.seeds),
        list(cfg.eval_suites),
    )
    return d


def _run_on_ray(cfg: SweepConfig, resume: bool, address: str | None, verbose: int) -> None:
    from ray import tune

    out = Path(cfg.out_dir).resolve()
    path = out / TUNE_DIR
    with ray_session(address):
        trainable = tune.with_resources(_tune_trial, {"cpu": cfg.cpus_per_trial})
        if resume:
            tuner = tune.Tuner.restore(str(path), trainable, resume_errored=True)
        else:
            space = {
                "sweep": _sweep_dict(cfg),
                "trial": tune.grid_search(cfg.trials()),
            }
            tuner = tune.Tuner(
                trainable,
                param_space=space,
                run_config=tune.RunConfig(
                    name=TUNE_DIR,
                    storage_path=str(out),
                    verbose=verbose,
                    failure_config=tune.FailureConfig(max_failures=2),
                ),
            )
        grid = tuner.fit()
        if grid.errors:
            first = str(grid.errors[0]).strip().splitlines()[-1]
            raise RuntimeError(f"{len(grid.errors)} trial(s) failed; first: {first}")


def _check_start(cfg: SweepConfig, resume: bool) -> None:
    out = Path(cfg.out_dir)
    state = out / TUNE_DIR
    if resume:
        if not state.is_dir():
            raise FileNotFoundError(f"nothing to resume: no sweep under {out} ({state} missing)")
        saved = json.loads((out / "sweep_config.json").read_text())
        if saved != json.loads(json.dumps(_sweep_dict(cfg))):
            raise ValueError(
                f"--resume must repeat the sweep's arguments ({out / 'sweep_config.json'})"
            )
    elif state.exists() or (out / RUNS_DIR).exists():
        raise ValueError(f"a sweep exists under {out}; pass --resume to continue it")


def run_sweep(
    cfg: SweepConfig,
    *,
    backend: str = "ray",
    address: str | None = None,
    resume: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Train every trial, score the models, aggregate the seeds; write ``sweep.json``.

    Args:
        backend: ``ray`` (Tune trials on the cluster) or ``local`` (one after another here).
        address: A Ray cluster to join (``None``: an embedded instance).
        resume: Continue the sweep under ``cfg.out_dir`` (same arguments).

    Returns:
        The content of ``sweep.json``: ``config``, ``trials`` (run, timesteps, wall time),
        ``leaderboard`` (entries, ranking) and ``seed_groups``.

    Raises:
        ValueError: A bad configuration, or a sweep that exists (without ``resume``).
        FileNotFoundError: ``resume`` without a sweep to resume.
        RuntimeError: A trial failed (after Tune's retries).
    """
    if backend not in ("local", "ray"):
        raise ValueError(f"backend must be 'local' or 'ray'; got {backend!r}")
    out = Path(cfg.out_dir)
    _check_start(cfg, resume)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "sweep_config.json", json.dumps(_sweep_dict(cfg), indent=1) + "\n")
    if backend == "ray":
        _run_on_ray(cfg, resume, address, verbose=1 if progress else 0)
    else:
        (out / TUNE_DIR).mkdir(exist_ok=True)
        runs = out / RUNS_DIR
        for trial in cfg.trials():
            if not (runs / cfg.run_name(trial) / "model.json").is_file():  # finished: kept
                train_trial(cfg, trial)
    result = score_sweep(cfg, backend=backend, address=address, progress=progress)
    atomic_write_text(out / RESULT_FILE, json.dumps(result, indent=1) + "\n")
    return result


def score_sweep(
    cfg: SweepConfig, *, backend: str = "local", address: str | None = None, progress: bool = False
) -> dict[str, Any]:
    """Fly every finished trial's model through ``cfg.eval_suites`` and aggregate its seeds."""
    runs = Path(cfg.out_dir).resolve() / RUNS_DIR
    trials, specs = [], []
    for trial in cfg.trials():
        run = runs / cfg.run_name(trial)
        meta_path = run / "model.json"
        if not meta_path.is_file():
            raise RuntimeError(f"trial {run.name} has no model.json: it did not finish")
        meta = json.loads(meta_path.read_text())
        specs.append(str(run / "model.zip"))
        trials.append({
            "run": run.name, "algo": trial["algo"], "seed": trial["seed"], "grid": trial["grid"],
            "group": cfg.group(trial), "timesteps": meta["timesteps"],
            "wall_time_s": meta["wall_time_s"],
        })  # fmt: skip
    lb = LeaderboardConfig(
        entries=tuple(specs),
        suites=cfg.eval_suites,
        mc_n=cfg.eval_mc_n,
        max_cases=cfg.eval_max_cases,
        workers=1 if backend == "ray" else 2,
    )
    if backend == "ray":
        board = ray_leaderboard(lb, address=address, progress=progress)
    else:
        board = run_leaderboard(lb, progress=progress)
    for entry, trial in zip(board["entries"], trials, strict=True):
        entry["name"] = trial["run"]
        entry["group"] = trial["group"]
    board["ranking"] = {k: [Path(s).parent.name for s in v] for k, v in board["ranking"].items()}
    board["seed_groups"] = seed_groups(board)
    shown = public(board)
    return {
        "config": _sweep_dict(cfg),
        "trials": trials,
        "leaderboard": {k: shown[k] for k in ("config", "entries", "ranking") if k in shown},
        "seed_groups": board["seed_groups"],
    }


def summary_lines(result: dict[str, Any]) -> list[str]:
    """Per group and suite: mean +- std (ft) of E_bar over the seeds, and failed flights."""
    lines = []
    for group, g in result["seed_groups"].items():
        for suite, row in g["suites"].items():
            if row is None:
                lines.append(f"{group:>12} {suite:<12} n/a")
                continue
            lines.append(
                f"{group:>12} {suite:<12} E_bar {row['E_bar_mean_ft']:8.1f} +- "
                f"{row['E_bar_std_ft']:6.1f} ft over {len(g['members'])} seeds, "
                f"{row['n_failed_total']} failed flights"
            )
    return lines
