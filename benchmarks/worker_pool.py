"""A process pool whose workers never outlive the process that started them.

``concurrent.futures.ProcessPoolExecutor`` workers keep running when their parent is killed with
SIGKILL or SIGTERM (only SIGINT reaches the whole terminal process group), and so does
multiprocessing's resource tracker, which holds on while any worker keeps its pipe open. Each worker
here therefore

* asks the Linux kernel for SIGKILL when its parent dies (``prctl(PR_SET_PDEATHSIG)``), and
* runs a watchdog thread that ends the worker (``os._exit``) once ``os.getppid()`` is no longer
  the parent's pid (every 0.2 s; the portable fallback),

and the pool kills its workers at once when the parent leaves the ``with`` block through an
exception (SIGTERM is turned into one by the ``lucontrol`` command), instead of waiting for the
running jobs. With the workers gone the resource tracker sees its pipe close and exits too.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any

_PR_SET_PDEATHSIG = 1
WATCHDOG_PERIOD_S = 0.2


def _die_with_parent(parent_pid: int) -> None:
    """Arrange for this process to end when ``parent_pid`` does (see the module docstring)."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the line above ran
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(WATCHDOG_PERIOD_S)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _init_worker(
    parent_pid: int, initializer: Callable[..., Any] | None, initargs: tuple[Any, ...]
) -> None:
    _die_with_parent(parent_pid)
    if initializer is not None:
        initializer(*initargs)


def kill_workers(pool: ProcessPoolExecutor) -> None:
    """SIGKILL every worker of ``pool`` and drop its queued jobs (no waiting for running ones)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            p.kill()
    for p in processes:
        with contextlib.suppress(OSError, ValueError, AttributeError, AssertionError):
            p.join(timeout=5)


@contextlib.contextmanager
def worker_pool(
    workers: int,
    initializer: Callable[..., Any] | None = None,
    initargs: tuple[Any, ...] = (),
    env: dict[str, str] | None = None,
) -> Iterator[ProcessPoolExecutor]:
    """A spawned ``ProcessPoolExecutor`` of ``workers`` processes that die with this one.

    Args:
        workers: Number of processes.
        initializer: Run in each worker after the parent watchdog is armed.
        initargs: Its arguments.
        env: Environment variables the workers start with (e.g. ``NUMBA_NUM_THREADS=1``); this
            process's environment is restored afterwards.
    """
    old = {k: os.environ.get(k) for k in env or {}}
    os.environ.update(env or {})
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=mp.get_context("spawn"),
        initializer=_init_worker,
        initargs=(os.getpid(), initializer, tuple(initargs)),
    )
    try:
        yield pool
    except BaseException:
        kill_workers(pool)
        raise
    else:
        pool.shutdown(wait=True)
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
