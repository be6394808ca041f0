"""The whole reproduction: fly the jobs, diagnose Lu III (full run), write the report."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from benchmarks.reproduction.flights import (
    CONTROL_DT_S,
    MIN_CONTROL_DT_S,
    Reproduction,
    build_jobs,
    climb_available,
    run_jobs,
)
from benchmarks.reproduction.lu3_diagnosis import diagnose
from benchmarks.reproduction.report import write_report


def run_reproduction(
    out_dir: str | Path,
    quick: bool = False,
    workers: int | None = None,
    progress: bool = True,
    control_dt_s: float = CONTROL_DT_S,
) -> dict[str, Any]:
    """Fly everything, write ``REPRODUCTION.md``, ``reproduction.json`` and the figures into
    ``out_dir`` (atomically) and return the JSON summary.

    Raises:
        ValueError: if ``control_dt_s`` is not in [MIN_CONTROL_DT_S, 0.1] s.
    """
    dt = float(control_dt_s)
    if not MIN_CONTROL_DT_S <= dt <= 0.1:
        raise ValueError(
            f"control_dt_s must be in [{MIN_CONTROL_DT_S:g}, 0.1] s; got {control_dt_s!r}"
        )
    start = time.perf_counter()
    climb_ok, climb_error = climb_available()
    jobs = build_jobs(quick, climb_ok, dt)
    n_workers = workers or min(2, os.cpu_count() or 1)
    results = run_jobs(jobs, n_workers, progress)
    diagnosis = None
    if not quick:
        diagnosis = diagnose(include_nmpc=False)
    repro = Reproduction(
        results, climb_ok, climb_error, quick, time.perf_counter() - start, n_workers, dt,
        lu3_diagnosis=diagnosis,
    )  # fmt: skip
    return write_report(repro, Path(out_dir))
