"""``lucontrol montecarlo [--n 10000] [--policy lu3] [--seed 0] [--out DIR] [--json]
[--backend local|ray] [--address ADDR] [--shard-size N]``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def _montecarlo(args: argparse.Namespace) -> int:
    from benchmarks.commands._backend import check_local
    from benchmarks.monte_carlo import batched_monte_carlo, plot_monte_carlo, summary_line
    from lucontrol_env.commands._common import atomic_write_text, print_json

    if args.backend == "ray":
        from benchmarks.distributed import ray_monte_carlo

        result = ray_monte_carlo(
            args.n, args.policy, args.seed, address=args.address, shard_size=args.shard_size,
            progress=not args.json, per_flight=args.out is not None,
        )  # fmt: skip
    else:
        check_local(args, "shard_size")
        result = batched_monte_carlo(
            args.n, args.policy, args.seed, progress=not args.json, per_flight=args.out is not None
        )
    summary = {k: v for k, v in result.items() if k != "flights"}
    if args.out is not None:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "monte_carlo.json", json.dumps(result, indent=1) + "\n")
        try:
            plot_monte_carlo(result, str(out / "monte_carlo.png"))
        except ImportError:
            summary["plot"] = "skipped: matplotlib is not installed (extra [dev])"
    if args.json:
        print_json(summary)
    else:
        print(summary_line(summary))
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer; got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer; got {text!r}")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``montecarlo``."""
    from benchmarks.commands._backend import add_backend_arguments
    from benchmarks.monte_carlo import POLICIES

    p = sub.add_parser(
        "montecarlo",
        help="N randomised climbs of a Lu controller in one batched env (paper's ranges)",
    )
    p.add_argument("--n", type=_positive_int, default=10_000, help="flights (default 10,000)")
    p.add_argument("--policy", default="lu3", choices=POLICIES)
    p.add_argument("--seed", type=int, default=0, help="seed of the random starts")
    p.add_argument(
        "--out", default=None, help="directory for monte_carlo.json (every flight) and a histogram"
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_backend_arguments(p)
    p.add_argument(
        "--shard-size", type=_positive_int, default=None, metavar="N",
        help="flights per Ray task (default: 2 shards per CPU of the cluster, at most 5,000)",
    )  # fmt: skip
    p.set_defaults(func=_montecarlo)
