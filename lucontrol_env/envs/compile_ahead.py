"""Compile a flight's kernels in two processes at once on a fresh compile cache.

The first command on a fresh compile cache compiles the env's step, the start of a flight and the
policy's kernels (Lu's laws), one after the other: Numba compiles under one global lock per
process, so a process never compiles two things at once. They are independent, so with two or
more CPUs ``compile_for_flight`` starts a second process that makes the same env and compiles
its step (the largest part) into the shared on-disk cache, while the caller compiles the policy
(``policy.compile_kernels()``) and the start of a flight; then it waits for the second process and
loads the step from the cache. Each function is still compiled once, by one of the two processes,
and nothing is flown: the flight that follows is the same machine code's.

It starts only in the process that created the compile cache (``lucontrol_env._numba_cache.first_run``)
and only with more than one CPU; ``LUCONTROL_COMPILE_AHEAD=0`` turns it off and ``=1`` starts it on
any cache (the second process then loads the step from the cache: a test of the path). If the second process
fails for any reason, the caller compiles the step itself when it first steps, as without this
module.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from typing import Any

import gymnasium as gym

from lucontrol_env._numba_cache import first_run

#: What the second process runs: make the env and compile its step for float32 actions (the
#: policies' action dtype, which selects the step's compiled specialisation).
_CHILD = (
    "import json, sys\n"
    "import gymnasium as gym\n"
    "import lucontrol_env\n"
    "spec = json.loads(sys.argv[1])\n"
    "gym.make(spec['env_id'], **spec['kwargs']).unwrapped.compile_kernels(start=False)\n"
)
#: Longest wait for the second process, s (it compiles in about 15 s on two cores).
_WAIT_S = 600.0


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class BackgroundCompile:
    """The second process compiling an env's flight core, or nothing (``started`` false).

    A context manager: leaving it stops the process if it is still running.
    """

    def __init__(self, process: subprocess.Popen[bytes] | None) -> None:
        self._process = process

    @property
    def started(self) -> bool:
        """Whether a second process was started."""
        return self._process is not None

    def wait(self) -> bool:
        """Wait for the second process; whether it compiled the flight core (exit status 0)."""
        if self._process is None:
            return False
        try:
            return self._process.wait(timeout=_WAIT_S) == 0
        except subprocess.TimeoutExpired:
            self.stop()
            return False

    def stop(self) -> None:
        """Stop the second process if it is still running."""
        if self._process is not None and self._process.poll() is None:
            self._process.kill()
            self._process.wait()

    def __enter__(self) -> BackgroundCompile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def compile_for_flight(env_id: str, kwargs: dict[str, Any], env: gym.Env, policy: Any) -> bool:
    """On a fresh compile cache with more than one CPU, compile what a flight of ``policy`` in
    ``env`` (``gym.make(env_id, **kwargs)``) needs, split over two processes (see the module
    docstring); otherwise do nothing (the flight compiles as it goes).

    Returns:
        Whether the second process compiled the step.
    """
    with step_ahead(env_id, kwargs) as ahead:
        if not ahead.started:
            return False
        compile_kernels = getattr(policy, "compile_kernels", None)
        if callable(compile_kernels):
            compile_kernels()
        compile_env = getattr(env.unwrapped, "compile_kernels", None)
        if callable(compile_env):
            compile_env(step=False)
        return ahead.wait()


def step_ahead(env_id: str, kwargs: dict[str, Any] | None = None) -> BackgroundCompile:
    """Start compiling ``gym.make(env_id, **kwargs)``'s step in a second process, when this
    process created the compile cache and has more than one CPU (see the module docstring).

    Args:
        env_id: A registered env id.
        kwargs: The env's keyword arguments (JSON-serialisable; otherwise nothing starts).
    """
    mode = os.environ.get("LUCONTROL_COMPILE_AHEAD", "")
    if mode not in ("", "0", "1"):
        raise ValueError(f"LUCONTROL_COMPILE_AHEAD must be 0, 1 or unset; got {mode!r}")
    if mode == "0" or (mode == "" and not (first_run() and _cpus() >= 2)):
        return BackgroundCompile(None)
    try:
        spec = json.dumps({"env_id": env_id, "kwargs": kwargs or {}})
    except (TypeError, ValueError):
        return BackgroundCompile(None)
    process = subprocess.Popen(
        [sys.executable, "-c", _CHILD, spec],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    return BackgroundCompile(process)
