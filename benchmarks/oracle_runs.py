"""Running the oracle of one task: the solve with IPOPT's log kept off stdout, and the
``lucontrol oracle`` command line stored beside each bound (used by ``lucontrol oracle`` and by
``lucontrol report oracle-bounds``)."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from typing import Any

from lucontrol_env.trajopt.oracle import OracleSettings
from lucontrol_env.trajopt.oracle_replay import run_oracle


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Send everything written to file descriptor 1 (IPOPT's log included) to stderr."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def oracle_command(
    env_id: str,
    env_args: list[str],
    perturb: list[str],
    intervals: int,
    coarse_intervals: int | None,
    mach_limit: str,
) -> str:
    """The ``lucontrol oracle`` command line that computes a bound (stored beside it)."""
    parts = ["lucontrol", "oracle", env_id]
    parts += [f"--env-arg {a}" for a in env_args] + [f"--perturb {p}" for p in perturb]
    parts += [f"--intervals {intervals}"]
    if coarse_intervals is not None:
        parts += [f"--coarse-intervals {coarse_intervals}"]
    parts += [f"--mach-limit {mach_limit}", "--json"]
    return " ".join(parts)


def oracle_bound(
    env_id: str,
    env_kwargs: dict[str, Any],
    settings: OracleSettings,
    coarse_intervals: int | None,
    command: str,
    *,
    progress: bool = False,
    log_to_stderr: bool = True,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Solve and replay the oracle of one task
    (``lucontrol_env.trajopt.oracle_replay.run_oracle``).

    Returns:
        ``(result, flight)``: the JSON-ready result with its ``command``, and the optimal and
        replayed flights (for a figure).
    """
    with stdout_to_stderr() if log_to_stderr else contextlib.nullcontext():
        result = run_oracle(env_id, env_kwargs, settings, coarse_intervals, progress)
    flight = result.pop("_flight")
    result["command"] = command
    return result, flight
