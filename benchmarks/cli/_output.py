"""Output locations of the commands: checked before any work, written as one set.

A command that writes a folder of files that belong together (``reproduce``, ``leaderboard``,
``montecarlo``) writes them into a temporary sibling folder ``.NAME.tmp-PID`` and only then puts
that folder in place of ``NAME``: on Linux with one ``renameat2(RENAME_EXCHANGE)`` (atomic: at
every instant ``NAME`` is either the previous complete set or the new complete set), elsewhere with
two renames (the previous set waits in ``.NAME.old-PID`` in between and is put back by the next
run if the process died there). A killed run therefore never leaves a folder that mixes two runs;
its temporary folder is removed by the next run once its process is gone. Two runs never write one
folder at once: the first holds an exclusive lock on it (``flock`` of a file named by the folder's
path in the temporary directory, ``lock_file``; released when the process ends however it
ends) from the check to the end, and the second is refused.

No command writes into the installed packages (``lucontrol_env``, ``baselines``, ``benchmarks``):
their data files are shipped, and are regenerated only by a maintainer's explicit flag (e.g.
``lucontrol trajopt --update-shipped-reference``).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import hashlib
import importlib.util
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from benchmarks.cli.main import UsageError

#: Suffixes ``matplotlib`` can write that the commands accept for a figure.
IMAGE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")

_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
#: The packages of this distribution, whose folders no command writes into.
PACKAGES = ("lucontrol_env", "baselines", "benchmarks")
#: Output locks this process holds (path -> open file), kept until the process ends.
_LOCKS: dict[Path, int] = {}


def package_folders() -> list[Path]:
    """The installed folders of ``PACKAGES`` (found without importing them)."""
    folders = []
    for name in PACKAGES:
        spec = importlib.util.find_spec(name)
        for location in (spec.submodule_search_locations or []) if spec else []:
            folders.append(Path(location).resolve())
    return folders


def refuse_package_path(path: str | Path, option: str) -> None:
    """Refuse an output inside an installed package folder (its shipped files would change).

    Raises:
        UsageError: One line naming the path and the package folder.
    """
    resolved = Path(path).resolve()
    for folder in package_folders():
        if resolved == folder or folder in resolved.parents:
            raise UsageError(
                f"{option} {path} is inside the installed package folder {folder}; "
                "write outputs elsewhere (its shipped files are not outputs)"
            )


def lock_file(target: Path) -> Path:
    """The lock file of an output folder: named by the SHA-256 of its resolved path, in a folder
    of this user's in the temporary directory (nothing is left beside the output)."""
    digest = hashlib.sha256(str(target.resolve()).encode()).hexdigest()[:32]
    uid = os.getuid() if hasattr(os, "getuid") else 0
    return Path(tempfile.gettempdir()) / f"lucontrol-output-locks-{uid}" / f"{digest}.lock"


def lock_output(target: Path, option: str) -> None:
    """Hold an exclusive lock on ``target`` for the rest of this process (``lock_file``);
    a no-op where ``fcntl`` does not exist or the lock file cannot be made.

    Raises:
        UsageError: Another live process holds it (one line with that process's id).
    """
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        return
    key = target.resolve()
    if key in _LOCKS:
        return
    lock = lock_file(key)
    try:
        lock.parent.mkdir(mode=0o700, exist_ok=True)
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o600)
    except OSError:  # no private temporary folder: run unlocked rather than not at all
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
        os.close(fd)
        raise UsageError(
            f"{option} {target} is being written by another run (process {holder}); wait for it "
            "to finish or give another folder"
        ) from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, str(os.getpid()).encode(), 0)
    _LOCKS[key] = fd


def check_figure_path(path: str, option: str) -> Path:
    """An image file the command may write, checked before any work.

    Raises:
        UsageError: an empty path, a suffix that is not an image format, a folder, or a parent
            folder that cannot be created or written.
    """
    if not path or not path.strip():
        raise UsageError(f"{option} must name a file; got an empty string")
    p = Path(path)
    if path.endswith(("/", os.sep)) or p.suffix.lower() not in IMAGE_SUFFIXES:
        raise UsageError(
            f"{option} {path!r} must end in an image format: {', '.join(IMAGE_SUFFIXES)}"
        )
    check_file_path(path, option)
    return p


def check_file_path(path: str, option: str) -> Path:
    """A file the command may (re)write, checked before any work (its folder is created).

    Raises:
        UsageError: an empty path, a folder, or a parent that cannot be created or written.
    """
    if not path or not path.strip():
        raise UsageError(f"{option} must name a file; got an empty string")
    p = Path(path)
    if p.is_dir() or path.endswith(("/", os.sep)):
        raise UsageError(f"{option} {path} is a folder; give a file name")
    refuse_package_path(p, option)
    _check_writable_folder(p.parent, option, path)
    return p


def check_output_dir(path: str, option: str, marker: str) -> Path:
    """A folder the command may replace with its output set, checked before any work, and
    locked for this process (``lock_output``).

    Allowed: a folder that does not exist yet, an empty one, or a previous output of the same
    command (it holds ``marker``), outside the installed packages. Stale temporary folders of
    killed runs are cleaned up here.

    Raises:
        UsageError: an empty path, an existing file, a folder holding other files, a folder in
            an installed package, one another run is writing, or a parent that cannot be created
            or written.
    """
    if not path or not path.strip():
        raise UsageError(f"{option} must name a folder; got an empty string")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"{option} {path} is a file, not a folder")
    if p.resolve() in (Path.cwd().resolve(), Path.home().resolve(), Path("/")):
        raise UsageError(f"{option} {path} would replace a working folder; give a new folder")
    refuse_package_path(p, option)
    _check_writable_folder(p.resolve().parent, option, path)
    lock_output(p, option)
    _recover(p)
    if p.is_dir():
        entries = [e.name for e in p.iterdir()]
        if entries and marker not in entries:
            raise UsageError(
                f"{option} {path} holds files that are not a previous output ({marker} is "
                "missing); give a new or empty folder"
            )
    return p


def _check_writable_folder(folder: Path, option: str, path: str) -> None:
    """Create ``folder`` if needed and prove it writable with a probe file."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot create {folder} ({exc.strerror})") from None
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot write into {folder} ({exc.strerror})") from None


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _siblings(target: Path, kind: str) -> list[tuple[Path, int]]:
    out: list[tuple[Path, int]] = []
    prefix = f".{target.name}.{kind}-"
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        return out
    for entry in parent.iterdir():
        if entry.name.startswith(prefix):
            try:
                out.append((entry, int(entry.name[len(prefix) :])))
            except ValueError:
                continue
    return out


def _recover(target: Path) -> None:
    """Remove temporary folders of dead runs; put back a previous set a run died swapping out."""
    for folder, pid in _siblings(target, "old"):
        if pid != os.getpid() and not _pid_alive(pid):
            if not target.exists():
                os.rename(folder, target)
            else:
                shutil.rmtree(folder, ignore_errors=True)
    for folder, pid in _siblings(target, "tmp"):
        if pid != os.getpid() and not _pid_alive(pid):
            shutil.rmtree(folder, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux ``renameat2``); False where it is not available."""
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError, TypeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p]
    renameat2.argtypes += [ctypes.c_uint]
    rc = renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    return rc == 0


@contextlib.contextmanager
def output_set(target: str | Path) -> Iterator[Path]:
    """Yield an empty temporary folder beside ``target``; on success put it in place of
    ``target`` as described in the module docstring, on any failure remove it."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.parent / f".{target.name}.tmp-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if not target.exists():
        os.rename(tmp, target)
    elif _exchange(tmp, target):
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        old = target.parent / f".{target.name}.old-{os.getpid()}"
        os.rename(target, old)
        os.rename(tmp, target)
        shutil.rmtree(old, ignore_errors=True)
