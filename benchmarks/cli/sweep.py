"""``lucontrol sweep --algo ppo,sac --seeds 0-9 [--hp KEY=VALUE ...] [--grid KEY=[A, B]]
[--timesteps N] [--out DIR] [--resume] [--backend local|ray] [--address ADDR]``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import lucontrol_env
from benchmarks.cli import train as train_command
from benchmarks.cli._backend import add_backend_arguments, check_local
from benchmarks.leaderboard.config import SUITE_ORDER
from benchmarks.sweep import SweepConfig, parse_seeds, run_sweep, summary_lines
from lucontrol_env.io import print_json


def _parse_grid(items: list[str]) -> dict:
    import yaml

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            values = yaml.safe_load(value) if sep else None
        except yaml.YAMLError:
            values = None
        if not key.strip() or not isinstance(values, list) or not values:
            raise ValueError(f"--grid must look like KEY=[V1, V2]; got {item!r}")
        out[key.strip()] = values
    return out


def _sweep(args: argparse.Namespace) -> int:
    if args.backend == "local":
        check_local(args)
    if args.env not in lucontrol_env.ENV_IDS:
        raise ValueError(f"unknown env {args.env!r}; allowed: {', '.join(lucontrol_env.ENV_IDS)}")
    if not args.out or not args.out.strip():
        raise ValueError("--out must name a folder; got an empty string")
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise ValueError(f"--out {args.out} is a file, not a folder")
    if "monte_carlo" in args.eval_suites and not 1 <= args.eval_mc_n <= 100_000:
        raise ValueError(f"--eval-mc-n must be within [1, 100,000]; got {args.eval_mc_n}")
    cfg = SweepConfig(
        algos=tuple(a.strip() for a in args.algo.split(",")),
        seeds=parse_seeds(args.seeds),
        env_id=args.env,
        timesteps=args.timesteps,
        hp=_parse_hp(train_command, args.hp),
        grid=_parse_grid(args.grid),
        out_dir=args.out,
        checkpoint_freq=args.checkpoint_freq,
        eval_freq=args.eval_freq,
        n_envs=args.n_envs,
        cpus_per_trial=args.cpus_per_trial,
        eval_suites=tuple(args.eval_suites),
        eval_mc_n=args.eval_mc_n,
        eval_max_cases=args.eval_max_cases,
    )
    try:
        import stable_baselines3  # noqa: F401
    except ImportError as exc:
        raise ImportError("sweeps train agents: pip install 'lucontrol[rl,distributed]'") from exc
    result = run_sweep(
        cfg, backend=args.backend, address=args.address, resume=args.resume,
        progress=not args.json,
    )  # fmt: skip
    sys.stderr.write(f"sweep: {len(result['trials'])} trials -> {args.out}/sweep.json\n")
    if args.json:
        print_json(result)
    else:
        print("\n".join(summary_lines(result)))
    return 0


def _parse_hp(train_command: object, items: list[str]) -> dict:
    """``--hp`` read exactly as ``lucontrol train`` reads it."""
    parse = getattr(train_command, "parse_hp", None) or getattr(train_command, "_parse_hp")  # noqa: B009
    return dict(parse(items))


def _nonnegative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0; got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0; got {text!r}")
    return value


def _positive_int(text: str) -> int:
    value = _nonnegative_int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer; got {text!r}")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep``."""
    p = sub.add_parser(
        "sweep",
        help="train algorithms x seeds as Ray Tune trials, resumable; seed statistics on the suites",
        description="Every (algorithm, seed[, grid point]) is one 'lucontrol train' run in "
        "DIR/runs/; Tune's state is in DIR/tune (--resume continues it after a crash). The "
        "finished models are flown through the leaderboard suites and each algorithm's seeds "
        "aggregated into DIR/sweep.json.",
    )
    p.add_argument("--algo", required=True, metavar="A,B", help="algorithms, e.g. ppo,sac")
    p.add_argument("--seeds", required=True, metavar="SEEDS", help="e.g. 0-9 or 0,3,7")
    p.add_argument("--env", default="LuClimb-v0", metavar="ENV_ID", help="env to train on")
    p.add_argument("--timesteps", type=_positive_int, default=None, metavar="N",
                   help="steps per trial (default: the hyperparameter file's)")  # fmt: skip
    p.add_argument("--hp", action="append", default=[], metavar="KEY=VALUE",
                   help="override as in 'lucontrol train'; ALGO:KEY=VALUE for one algorithm (repeatable)")  # fmt: skip
    p.add_argument("--grid", action="append", default=[], metavar="KEY=[A, B]",
                   help="sweep a hyperparameter over a YAML list (repeatable: the product)")  # fmt: skip
    p.add_argument("--out", default="runs/sweep", metavar="DIR", help="output directory")
    p.add_argument("--resume", action="store_true", help="continue the sweep in DIR")
    p.add_argument("--checkpoint-freq", type=_positive_int, default=20_000, metavar="N",
                   help="checkpoint every N steps (default 20,000)")  # fmt: skip
    p.add_argument("--eval-freq", type=_nonnegative_int, default=0, metavar="N",
                   help="evaluate during training every N steps (default 0: never)")  # fmt: skip
    p.add_argument("--n-envs", type=_positive_int, default=None, help="override n_envs")
    p.add_argument("--cpus-per-trial", type=_positive_int, default=1, metavar="N",
                   help="CPUs (torch threads) per trial (default 1)")  # fmt: skip
    p.add_argument("--eval-suites", nargs="+", choices=SUITE_ORDER,
                   default=["table1", "monte_carlo"], help="suites the models are flown through")  # fmt: skip
    p.add_argument("--eval-mc-n", type=_nonnegative_int, default=20, metavar="N",
                   help="Monte-Carlo cases (default 20)")  # fmt: skip
    p.add_argument("--eval-max-cases", type=_positive_int, default=None, metavar="N",
                   help="first N cases of each suite")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print sweep.json")
    add_backend_arguments(p)
    p.set_defaults(func=_sweep)
