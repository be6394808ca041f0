"""Run folders: created exclusively, held by one process at a time, found again on resume.

A fresh run without ``run_name`` creates ``<out>/<env>__<algo>__<seed>__<time>`` with
``os.mkdir`` (never ``exist_ok``); when another run created that name in the same second, it
takes ``<time>-2``, ``<time>-3``, ... so two runs never share a folder. Every run (fresh, named or
resumed) holds an exclusive lock on ``<run>/.lock`` while it trains: a second process that would
train into the same folder (the same ``--run-name``, or two ``--resume`` of one run) is refused
in one line instead of mixing its files with the first one's.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from baselines.rl.callbacks import latest_checkpoint, salvage_checkpoint
from baselines.rl.config import TrainConfig

try:  # POSIX; elsewhere runs are not locked (the exclusive folder creation still holds)
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

LOCK_FILE = ".lock"
#: How many same-second runs of one env/algo/seed get a folder before giving up.
MAX_SAME_SECOND_RUNS = 10_000


def claim_run_dir(cfg: TrainConfig, now_s: float | None = None) -> tuple[Path, bool]:
    """The folder a fresh (not resumed) run trains into, and whether this call created it.

    Without ``run_name`` the folder is always new (see the module docstring). A named folder
    that exists without a checkpoint (left by a run stopped before its first one) is reused; the
    run's lock (``hold_run_lock``) refuses it while another process trains there.

    Raises:
        ValueError: the named run has a checkpoint already (continue it with ``--resume``).
    """
    out = Path(cfg.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if cfg.run_name:
        run_dir = out / cfg.run_name
        if (run_dir / "checkpoints" / "latest.json").exists():
            raise ValueError(f"run {run_dir} exists already; pass --resume to continue it")
        try:
            run_dir.mkdir()
        except FileExistsError:
            return run_dir, False
        return run_dir, True
    base = cfg.default_run_name(now_s)
    for k in range(1, MAX_SAME_SECOND_RUNS + 1):
        run_dir = out / (base if k == 1 else f"{base}-{k}")
        try:
            run_dir.mkdir()
        except FileExistsError:
            continue
        return run_dir, True
    raise ValueError(f"{MAX_SAME_SECOND_RUNS} runs named {base} exist under {out}; pass --run-name")


@contextmanager
def hold_run_lock(run_dir: Path) -> Iterator[None]:
    """Hold ``run_dir``'s lock for the ``with`` block (released when the process ends, too).

    Raises:
        ValueError: another process holds it (it is training in this folder now).
    """
    if fcntl is None:  # pragma: no cover - no advisory locks on this platform
        yield
        return
    fd = os.open(run_dir / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ValueError(
                f"run {run_dir} is being trained by another process now; wait for it to end, or "
                "give this run another --run-name"
            ) from None
        yield
    finally:
        os.close(fd)


def _run_order(run: Path) -> tuple[int, int, str]:
    """Sort key of a run folder by its time stamp and same-second number (``<time>-<k>``)."""
    stamp = run.name.rsplit("__", 1)[-1]
    time_part, _, k = stamp.partition("-")
    if time_part.isdigit() and (not k or k.isdigit()):
        return int(time_part), int(k or 1), run.name
    return -1, 0, run.name


def find_run_dir(cfg: TrainConfig, needs_vecnormalize: bool = False) -> Path:
    """The run directory to resume: ``run_name`` if given, else the newest run of this
    env/algo/seed under ``out_dir`` that has a checkpoint (a complete one, or what a run killed
    during its first checkpoint left, see ``salvage_checkpoint``).

    Raises:
        FileNotFoundError: no such run with a checkpoint.
    """
    out = Path(cfg.out_dir)
    if cfg.run_name:
        candidates = [out / cfg.run_name]
    else:
        found = (p for p in out.glob(f"{cfg.run_prefix()}__*") if p.is_dir())
        candidates = sorted(found, key=_run_order, reverse=True)
    for run in candidates:
        if latest_checkpoint(run / "checkpoints") is not None:
            return run
        if salvage_checkpoint(run / "checkpoints", needs_vecnormalize) is not None:
            return run
    raise FileNotFoundError(
        f"nothing to resume: no run {cfg.run_name or cfg.run_prefix() + '__*'} with a checkpoint "
        f"under {out}"
    )


def resume_point(cfg: TrainConfig, needs_vecnormalize: bool) -> tuple[Path, dict[str, Any]]:
    """The run to resume (``find_run_dir``) and its checkpoint; one salvaged from a run
    killed while it wrote the checkpoint is reported on stderr with what it lost."""
    run_dir = find_run_dir(cfg, needs_vecnormalize=needs_vecnormalize)
    ckpt = latest_checkpoint(run_dir / "checkpoints") or salvage_checkpoint(
        run_dir / "checkpoints", needs_vecnormalize=needs_vecnormalize
    )
    assert ckpt is not None  # find_run_dir returns only runs with one
    if ckpt.get("salvaged"):
        lost = list(ckpt["missing"])
        if cfg.algo in ("sac", "td3") and "replay_buffer" not in ckpt and not lost:
            lost.append("replay buffer")
        sys.stderr.write(
            f"resuming {run_dir.name} from {ckpt['model'].name}, the checkpoint the run was "
            f"writing when it stopped" + (f"; lost: {', '.join(lost)}" if lost else "") + "\n"
        )
    return run_dir, ckpt
