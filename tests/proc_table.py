"""The live processes of this machine, read from ``/proc`` (Linux): what the fault tests look for
after killing a command."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple


class Process(NamedTuple):
    """One process: its id, state letter, process group, session and command line."""

    pid: int
    state: str
    group: int
    session: int
    command: str


def live_processes() -> list[Process]:
    """Every process that is not a zombie (``/proc/PID/stat`` fields 3, 5 and 6)."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if fields[0] != "Z":
            out.append(Process(int(entry.name), fields[0], int(fields[2]), int(fields[3]), cmd))
    return out
