"""The watchdog of an embedded Ray instance: it outlives a killed driver by a moment and ends the
Ray processes of the driver's session (Linux; started by ``benchmarks.distributed``).

A driver killed with SIGKILL takes most of its embedded instance with it (Ray's GCS and raylet
die with their parent), but Ray's two per-node agents (``ray::DashboardAgent``,
``ray::RuntimeEnvAgent``) then report the raylet's death to the dead GCS with a 60 s timeout
written into Ray, and no setting shortens it. So the driver starts this script as a child once
the instance is up, with a pipe on its stdin whose write end only the driver holds:

* the driver ends the session normally: it writes one byte after ``ray.shutdown()``; the
  watchdog exits and does nothing else;
* the driver dies in any way: the pipe gives end-of-file at once, and the watchdog sends SIGKILL
  to every process that still holds a file of that session's directory open for writing (each
  Ray process of a session writes its logs there; the directory is new for every ``ray.init``, so another
  run's or another user's Ray is never touched), again until none is left (at most
  ``KILL_FOR_S``).

It needs nothing but the standard library (it runs as ``python -I -S`` on this file) and ignores
the terminal's SIGINT and SIGHUP, which reach the driver's whole process group.
"""

from __future__ import annotations

import os
import signal
import sys
import time

#: How long after the driver's death the watchdog keeps looking for processes of the session.
KILL_FOR_S = 5.0
#: Pause between two looks.
POLL_S = 0.2


def session_processes(session_dir: str) -> list[int]:
    """PIDs (other than this one) with a file under ``session_dir`` open for writing, from
    ``/proc`` (every Ray process of the session writes its logs there; a reader such as
    ``tail -f`` of a log is left alone)."""
    root = os.path.realpath(session_dir).rstrip(os.sep) + os.sep
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit() and int(entry) != os.getpid() and _writes_under(int(entry), root):
            found.append(int(entry))
    return found


def _writes_under(pid: int, root: str) -> bool:
    """Process ``pid`` has a file under the directory ``root`` (ending in ``/``) open for
    writing (``False`` if it is gone meanwhile or another user's)."""
    try:
        for fd in os.listdir(f"/proc/{pid}/fd"):
            if not os.readlink(f"/proc/{pid}/fd/{fd}").startswith(root):
                continue
            with open(f"/proc/{pid}/fdinfo/{fd}") as info:
                flags = next(int(x.split()[1], 8) for x in info if x.startswith("flags:"))
            if flags & os.O_ACCMODE in (os.O_WRONLY, os.O_RDWR):
                return True
    except (OSError, StopIteration):
        return False
    return False


def end_session(session_dir: str) -> int:
    """SIGKILL the processes of the session until none is left or ``KILL_FOR_S`` passed;
    how many were killed."""
    deadline = time.monotonic() + KILL_FOR_S
    killed: set[int] = set()
    while True:
        pids = session_processes(session_dir)
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
                killed.add(pid)
            except OSError:
                pass
        if not pids or time.monotonic() > deadline:
            return len(killed)
        time.sleep(POLL_S)


def main(argv: list[str]) -> int:
    """``ray_watchdog.py SESSION_DIR``: wait on stdin, then act as the module docstring says."""
    (session_dir,) = argv
    for sig in (signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, signal.SIG_IGN)
    if os.read(sys.stdin.fileno(), 1):
        return 0
    end_session(session_dir)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
