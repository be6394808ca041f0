"""The compile cache is keyed on the sources compiled code can see, and on nothing else.

Numba freezes module constants into machine code (the state envelope of
``lucontrol_env.model.state``, say) and checks only each function's own file, so the cache
directory is named by a hash of the compiled modules' import closure
(``lucontrol_env._numba_cache.source_hash``): editing such a constant must start a new
cache, editing a command's help text must not.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from lucontrol_env._numba_cache import compiled_closure, source_hash

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture()
def tree(tmp_path: Path) -> Path:
    for package in ("lucontrol_env", "baselines", "benchmarks"):
        shutil.copytree(
            REPO / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__", "data")
        )
    return tmp_path


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1))


def test_the_closure_holds_the_compiled_modules_and_what_they_import():
    closure = set(compiled_closure(REPO))
    # compiled modules, and modules whose constants compiled code reads
    assert {"lucontrol_env.sim.kernel", "lucontrol_env.model.state", "baselines.lu_law"} <= closure
    assert "lucontrol_env.sim.layout" in closure and "lucontrol_env.sim.observation" in closure
    # nothing of the command line, the reports or the envs' Python shell
    assert not any(m.startswith("benchmarks") for m in closure)
    assert "lucontrol_env.envs.flight_env" not in closure


def test_editing_a_constant_compiled_code_reads_changes_the_cache(tree: Path):
    before = source_hash(tree)
    assert source_hash(tree) == before  # the key is a pure function of the sources
    _edit(
        tree / "lucontrol_env" / "model" / "state.py",
        '"velocity_fps", "V", "ft/s", "ft/s", 1.0, 1000.0, 50.0, 3000.0',
        '"velocity_fps", "V", "ft/s", "ft/s", 1.0, 1000.0, 50.0, 3100.0',
    )
    assert source_hash(tree) != before


def test_editing_a_help_text_keeps_the_cache(tree: Path):
    before = source_hash(tree)
    _edit(tree / "benchmarks" / "cli" / "main.py", "speed benchmark", "speed benchmarks")
    _edit(tree / "lucontrol_env" / "envs" / "flight_env.py", "Fly one control interval.", "Fly on.")
    assert source_hash(tree) == before
