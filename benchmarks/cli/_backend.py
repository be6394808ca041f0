"""Arguments shared by the commands that run locally or on Ray."""

from __future__ import annotations

import argparse


def add_backend_arguments(p: argparse.ArgumentParser) -> None:
    """``--backend local|ray`` and ``--address ADDR`` (shared by the commands that scale out)."""
    p.add_argument(
        "--backend", choices=("local", "ray"), default="local",
        help="local: this machine's processes (default); ray: Ray tasks (extra [distributed])",
    )  # fmt: skip
    p.add_argument(
        "--address", default=None, metavar="ADDR",
        help="with --backend ray: join the cluster at ADDR (host:port from 'ray start --head'); "
        "default: start an embedded Ray instance on this machine",
    )  # fmt: skip


def check_local(args: argparse.Namespace, *ray_only: str) -> None:
    """Raise ``ValueError`` if a Ray-only option is set with ``--backend local``."""
    given = [
        f"--{name.replace('_', '-')}"
        for name in ("address", *ray_only)
        if getattr(args, name) is not None
    ]
    if args.backend == "local" and given:
        raise ValueError(f"{' and '.join(given)} need --backend ray")
