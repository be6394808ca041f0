"""Numba's on-disk cache, keyed on the package sources.

``@njit(cache=True)`` checks only the timestamp of each function's own file, so editing a callee
in another file (a table look-up, say) would leave its callers' cached machine code running the
old version. Every compiled function of the package therefore caches under a directory named by
a hash of all the package sources: any source change starts a fresh cache.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

_PACKAGES = ("lucontrol_env", "baselines")


def source_hash() -> str:
    """SHA-256 (first 16 hex digits) over the Python sources of the compiled packages."""
    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for package in _PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            digest.update(str(path.relative_to(root)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


#: Printed (stderr) by the first process on these sources: the flight model compiles now.
FIRST_RUN_MESSAGE = (
    "lucontrol: compiling the flight model, first run only (about 30 s; cached in {path})"
)


def configure_cache() -> None:
    """Point Numba's cache at ``~/.cache/lucontrol/numba/<source hash>`` (or
    ``$LUCONTROL_NUMBA_CACHE/<source hash>``), unless the user set ``NUMBA_CACHE_DIR``; say on
    stderr, once per set of sources, that the first flight will compile."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    import numba

    base = os.environ.get("LUCONTROL_NUMBA_CACHE") or Path.home() / ".cache" / "lucontrol" / "numba"
    target = Path(base) / source_hash()
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError:
        return
    numba.config.CACHE_DIR = str(target)  # type: ignore[attr-defined]
    try:  # the first process to create the marker says so, once per set of sources
        with open(target / ".compiled-by", "x") as fh:
            fh.write(f"{os.getpid()}\n")
    except OSError:
        return
    print(FIRST_RUN_MESSAGE.format(path=target), file=sys.stderr, flush=True)
