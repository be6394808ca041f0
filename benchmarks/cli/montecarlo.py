"""``lucontrol montecarlo [--n 10000] [--policy lu3] [--seed 0] [--out DIR] [--json]
[--backend local|ray] [--address ADDR] [--shard-size N]``."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from benchmarks.cli._backend import add_backend_arguments, check_local
from benchmarks.cli._output import check_output_dir, output_set
from benchmarks.distributed import ray_monte_carlo
from benchmarks.monte_carlo import POLICIES, batched_monte_carlo, plot_monte_carlo, summary_line
from lucontrol_env.io import atomic_write_text, print_json


def _montecarlo(args: argparse.Namespace) -> int:
    if not 0 <= args.seed < 2**32:
        raise ValueError(f"--seed must be within [0, 2**32); got {args.seed}")
    if args.backend == "local":
        check_memory(args.n)
    out = check_output_dir(args.out, "--out", "monte_carlo.json") if args.out is not None else None
    if args.backend == "ray":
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
    if out is not None:
        with output_set(out) as tmp:
            atomic_write_text(tmp / "monte_carlo.json", json.dumps(result, indent=1) + "\n")
            try:
                plot_monte_carlo(result, str(tmp / "monte_carlo.png"))
            except ImportError:
                summary["plot"] = "skipped: matplotlib is not installed (extra [dev])"
    if args.json:
        print_json(summary)
    else:
        print(summary_line(summary))
    return 0


#: Upper estimate of the memory one flight of the batched study needs (bytes): the vector env's
#: per-environment arrays (about 420 B), the controller's batched working arrays and the
#: per-flight results, with a margin.
BYTES_PER_FLIGHT = 4096


def available_memory_bytes() -> int | None:
    """``MemAvailable`` of ``/proc/meminfo`` (Linux), else free physical pages; None if unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(n: int) -> None:
    """Refuse a study that cannot fit in this machine's memory, before any work (ValueError with
    the estimate and the largest ``--n`` that fits in 80 % of the available memory)."""
    need = n * BYTES_PER_FLIGHT
    free = available_memory_bytes()
    if free is not None and need > 0.8 * free:
        fits = int(0.8 * free // BYTES_PER_FLIGHT)
        raise ValueError(
            f"--n {n:,} needs about {need / 1e9:,.1f} GB ({BYTES_PER_FLIGHT:,} B per flight); "
            f"{free / 1e9:,.1f} GB are available: give --n at most {fits:,} (or --backend ray)"
        )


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
    p = sub.add_parser(
        "montecarlo",
        help="N randomised climbs of a Lu controller or the NMPC in one batched env (paper's ranges)",
    )
    p.add_argument("--n", type=_positive_int, default=10_000, help="flights (default 10,000)")
    p.add_argument("--policy", default="lu3", choices=POLICIES, help="Lu controller or nmpc to fly")
    p.add_argument("--seed", type=int, default=0, help="seed of the random starts")
    p.add_argument(
        "--out",
        default=None,
        help="folder for monte_carlo.json (every flight) and a histogram, replaced as a whole "
        "when the run completes (new, empty, or a previous Monte-Carlo output)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_backend_arguments(p)
    p.add_argument(
        "--shard-size", type=_positive_int, default=None, metavar="N",
        help="flights per Ray task (default: 2 shards per CPU of the cluster, at most 5,000)",
    )  # fmt: skip
    p.set_defaults(func=_montecarlo)
