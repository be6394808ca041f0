"""Numba's on-disk cache, keyed on the sources of the compiled code.

``@njit(cache=True)`` checks only the timestamp of each function's own file, so editing a callee
in another file (a table look-up, say), or a module constant that compiled code froze into its
machine code (the state envelope of ``lucontrol_env.model.state``, say), would leave the cached
machine code running the old version. Every compiled function therefore caches under a directory
named by a hash of the sources of the *compiled closure*: the modules that use Numba and every
project module they import, transitively. Editing anything else (a command's help text, a report)
keeps the cache; editing anything compiled code can see starts a fresh one.
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
from pathlib import Path

_PACKAGES = ("lucontrol_env", "baselines", "benchmarks")
_ROOT = Path(__file__).resolve().parent.parent
_NAMES = "|".join(_PACKAGES)
_IMPORT = re.compile(
    rf"^[ \t]*(?:from[ \t]+((?:{_NAMES})[\w.]*)[ \t]+import[ \t]+\(?([\w, \t\n]+)\)?"
    rf"|import[ \t]+((?:{_NAMES})[\w.]*))",
    re.MULTILINE,
)
#: A module that compiles code: a Numba decorator or intrinsic.
_COMPILES = re.compile(r"@(?:numba\.)?(?:njit|jit|intrinsic|vectorize)\b|\brecompiled\(")


def _module_files(root: Path) -> dict[str, Path]:
    """Dotted module name -> source file, for every module of the packages under ``root``."""
    files: dict[str, Path] = {}
    for package in _PACKAGES:
        for path in (root / package).rglob("*.py"):
            parts = path.relative_to(root).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            files[".".join(parts)] = path
    return files


def _imports(source: str, modules: dict[str, Path]) -> set[str]:
    """The project modules ``source`` imports: ``from X import a`` is ``X.a`` when that is a
    module, else ``X``; ``import X`` is ``X``."""
    found: set[str] = set()
    for m in _IMPORT.finditer(source):
        base = m.group(1) or m.group(3)
        names = [n.strip().split(" as ")[0] for n in (m.group(2) or "").split(",") if n.strip()]
        submodules = {f"{base}.{n}" for n in names} & modules.keys()
        found |= submodules
        if len(submodules) < len(names) or not names:
            found.add(base)
    return found & modules.keys()


def compiled_closure(root: Path = _ROOT) -> list[str]:
    """The modules whose sources the compiled code depends on: every module that compiles code
    (a Numba decorator), and every project module those import, transitively (sorted)."""
    modules = _module_files(root)
    sources = {name: path.read_text(encoding="utf-8") for name, path in modules.items()}
    todo = [name for name, text in sources.items() if _COMPILES.search(text)]
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        todo.extend(_imports(sources[name], modules) - seen)
    return sorted(seen)


def source_hash(root: Path = _ROOT) -> str:
    """SHA-256 (first 16 hex digits) over the sources of ``compiled_closure``."""
    modules = _module_files(root)
    digest = hashlib.sha256()
    for name in compiled_closure(root):
        digest.update(name.encode())
        digest.update(modules[name].read_bytes())
    return digest.hexdigest()[:16]


_FIRST_RUN = False

#: Printed (stderr) by the first process on these sources: the flight model compiles now.
FIRST_RUN_MESSAGE = (
    "lucontrol: compiling the flight model, first run only (about 15-30 s; cached in {path})"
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
    global _FIRST_RUN
    _FIRST_RUN = True
    print(FIRST_RUN_MESSAGE.format(path=target), file=sys.stderr, flush=True)


def first_run() -> bool:
    """Whether this process is the first on the current sources' compile cache (it created the
    cache, so nothing of the flight model is compiled yet)."""
    return _FIRST_RUN
