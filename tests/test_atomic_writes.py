"""Nothing a user saved is lost or half written.

Every file the CLI writes goes through ``lucontrol_env.io``'s ``atomic_write_*``:
the bytes go to a temporary file beside the target, are flushed to disk, and the temporary file is
renamed over the target. These tests interrupt that (a failing rename, a disk that fills midway, a
Ctrl-C) and check that the previous file is intact and no temporary file is left; then they fly
the commands that write (``fly --plot``, ``bench --out``, the climb reference of ``trajopt``,
training checkpoints) through the same interruptions, and scan the sources for any write that
bypasses the helpers.
"""

from __future__ import annotations

import ast
import errno
import os
from pathlib import Path

import numpy as np
import pytest

from lucontrol_env import io as _common
from lucontrol_env.io import (
    atomic_write_bytes,
    atomic_write_files,
    atomic_write_text,
)

REPO = Path(__file__).resolve().parents[1]
OLD = b"previous contents, which must survive\n"


class Interrupted(Exception):
    """Stands for whatever stops a write: a signal, a full disk, a crash."""


class _FailingOs:
    """``os`` for ``_common``, with one function replaced by a failure (after ``after`` calls)."""

    def __init__(self, name: str, exc: BaseException, after: int = 0) -> None:
        self._name, self._exc, self._left = name, exc, after

    def __getattr__(self, attr: str):
        real = getattr(os, attr)
        if attr != self._name:
            return real

        def failing(*args, **kwargs):
            if self._left > 0:
                self._left -= 1
                return real(*args, **kwargs)
            raise self._exc

        return failing


class _HalfWrite:
    """A file object that writes half of what it is given, then fails as a full disk does."""

    def __init__(self, fh) -> None:
        self._fh = fh

    def write(self, data: bytes) -> int:
        self._fh.write(data[: len(data) // 2])
        self._fh.flush()
        raise OSError(errno.ENOSPC, "No space left on device")

    def __getattr__(self, attr):
        return getattr(self._fh, attr)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._fh.close()
        return False


def _disk_fills_midway(monkeypatch) -> None:
    real_fdopen = os.fdopen

    class _Os(_FailingOs):
        def __getattr__(self, attr):
            if attr == "fdopen":
                return lambda fd, mode="r", *a, **k: _HalfWrite(real_fdopen(fd, mode, *a, **k))
            return getattr(os, attr)

    monkeypatch.setattr(_common, "os", _Os("", Interrupted()))


INTERRUPTIONS = {
    "rename fails": lambda mp: mp.setattr(_common, "os", _FailingOs("replace", OSError("EIO"))),
    "ctrl-c before rename": lambda mp: mp.setattr(
        _common, "os", _FailingOs("fsync", KeyboardInterrupt())
    ),
    "disk fills midway": _disk_fills_midway,
}


def leftovers(directory: Path) -> list[str]:
    """Temporary files left in ``directory``."""
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


# ------------------------------------------------------------------------------ the helpers
def test_writes_and_replaces(tmp_path):
    target = tmp_path / "deep" / "er" / "report.json"
    atomic_write_text(target, "first")
    assert target.read_text() == "first"
    atomic_write_bytes(target, b"second")
    assert target.read_bytes() == b"second"
    assert leftovers(target.parent) == []


@pytest.mark.parametrize("how", list(INTERRUPTIONS))
def test_interrupted_write_leaves_the_previous_file_and_no_temporary(tmp_path, monkeypatch, how):
    target = tmp_path / "report.md"
    target.write_bytes(OLD)
    INTERRUPTIONS[how](monkeypatch)
    with pytest.raises((OSError, KeyboardInterrupt, Interrupted)):
        atomic_write_bytes(target, b"new contents " * 1000)
    assert target.read_bytes() == OLD
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("how", list(INTERRUPTIONS))
def test_interrupted_first_write_leaves_no_file_at_all(tmp_path, monkeypatch, how):
    target = tmp_path / "new.png"
    INTERRUPTIONS[how](monkeypatch)
    with pytest.raises((OSError, KeyboardInterrupt, Interrupted)):
        atomic_write_bytes(target, b"x" * 10000)
    assert not target.exists()
    assert leftovers(tmp_path) == []


def test_a_pair_is_written_in_full_before_either_is_replaced(tmp_path, monkeypatch):
    data, manifest = tmp_path / "ref.npz", tmp_path / "ref.json"
    data.write_bytes(OLD)
    manifest.write_bytes(b"old manifest")
    # the second temporary file fails to reach the disk: neither target may have changed
    monkeypatch.setattr(_common, "os", _FailingOs("fsync", KeyboardInterrupt(), after=1))
    with pytest.raises(KeyboardInterrupt):
        atomic_write_files({data: b"new data", manifest: b"new manifest"})
    assert data.read_bytes() == OLD and manifest.read_bytes() == b"old manifest"
    assert leftovers(tmp_path) == []
    monkeypatch.undo()
    atomic_write_files({data: b"new data", manifest: b"new manifest"})
    assert data.read_bytes() == b"new data" and manifest.read_bytes() == b"new manifest"


def test_new_files_get_ordinary_permissions_and_replaced_ones_keep_theirs(tmp_path):
    mask = os.umask(0o022)
    try:
        fresh = atomic_write_text(tmp_path / "fresh.txt", "x")
        assert fresh.stat().st_mode & 0o777 == 0o644  # not mkstemp's 0o600
        kept = tmp_path / "kept.txt"
        kept.write_text("old")
        kept.chmod(0o640)
        atomic_write_text(kept, "new")
        assert kept.stat().st_mode & 0o777 == 0o640
    finally:
        os.umask(mask)


def test_target_that_is_a_directory_is_refused_cleanly(tmp_path):
    (tmp_path / "out").mkdir()
    with pytest.raises(OSError):
        atomic_write_text(tmp_path / "out", "x")
    assert (tmp_path / "out").is_dir()
    assert leftovers(tmp_path) == []


# ------------------------------------------------------------------------------ the commands
def _main(argv: list[str], capsys) -> tuple[int, str]:
    from benchmarks.cli import main

    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    return code, capsys.readouterr().err


@pytest.mark.parametrize("how", list(INTERRUPTIONS))
def test_fly_plot_interrupted_keeps_the_previous_plot(tmp_path, monkeypatch, capsys, how):
    pytest.importorskip("matplotlib")
    plot = tmp_path / "flight.png"
    plot.write_bytes(OLD)
    INTERRUPTIONS[how](monkeypatch)
    argv = ["fly", "LuChallenge1-v0", "--policy", "trim-hold", "--control-dt-s", "0.5"]
    code, err = _main([*argv, "--plot", str(plot)], capsys)
    assert code in (2, 130) and len(err.strip().splitlines()) == 1, err
    assert plot.read_bytes() == OLD
    assert leftovers(tmp_path) == []
    monkeypatch.undo()
    code, err = _main([*argv, "--plot", str(plot)], capsys)
    assert code == 0, err
    assert plot.read_bytes().startswith(b"\x89PNG")
    assert leftovers(tmp_path) == []


def test_bench_out_interrupted_keeps_the_previous_results(tmp_path, monkeypatch, capsys):
    out = tmp_path / "bench.json"
    out.write_bytes(OLD)
    INTERRUPTIONS["rename fails"](monkeypatch)
    code, err = _main(["bench", "--quick", "--seconds", "0.05", "--out", str(out)], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert out.read_bytes() == OLD
    assert leftovers(tmp_path) == []


@pytest.fixture(scope="module")
def small_reference():
    """A 2 s flight of the run-time model from Challenge 1's trim, tabulated like the climb."""
    import gymnasium as gym

    from lucontrol_env.model.airframe import load_airframe
    from lucontrol_env.model.integrate import simulate
    from lucontrol_env.tasks.climb_data import tabulate

    af = load_airframe()
    ref = gym.make("LuChallenge1-v0").unwrapped.reference
    controls = np.tile(ref.initial_control, (101, 1))
    states = simulate(af.arrays, ref.initial_state, controls[:-1], 0.02)
    return tabulate(states, controls, 0.02, af, name="test-climb")


@pytest.mark.parametrize("how", list(INTERRUPTIONS))
def test_climb_reference_interrupted_keeps_the_previous_pair_loadable(
    tmp_path, monkeypatch, small_reference, how
):
    from lucontrol_env.tasks.climb_data import load_climb_reference, save_climb_reference

    npz, manifest = save_climb_reference(small_reference, tmp_path / "climb.npz")
    before = npz.read_bytes(), manifest.read_bytes()
    changed = small_reference.__class__(
        **{**small_reference.__dict__, "state": small_reference.state + 1.0}
    )
    INTERRUPTIONS[how](monkeypatch)
    with pytest.raises((OSError, KeyboardInterrupt, Interrupted)):
        save_climb_reference(changed, npz)
    assert (npz.read_bytes(), manifest.read_bytes()) == before
    assert leftovers(tmp_path) == []
    monkeypatch.undo()
    np.testing.assert_array_equal(load_climb_reference(npz).state, small_reference.state)


def test_climb_plot_goes_through_the_atomic_writer(tmp_path, monkeypatch, small_reference):
    pytest.importorskip("matplotlib")
    from benchmarks.cli.trajopt import plot_climb

    plot = tmp_path / "climb.png"
    plot.write_bytes(OLD)
    INTERRUPTIONS["rename fails"](monkeypatch)
    with pytest.raises(OSError):
        plot_climb(small_reference, str(plot))
    assert plot.read_bytes() == OLD and leftovers(tmp_path) == []


def _tiny_model(algo: str):
    import gymnasium as gym

    sb3 = pytest.importorskip("stable_baselines3")
    env = gym.make("LuChallenge1-v0", control_dt_s=0.5)
    kwargs = {"device": "cpu", "policy_kwargs": {"net_arch": [8]}}
    if algo == "PPO":
        return sb3.PPO("MlpPolicy", env, n_steps=16, batch_size=16, **kwargs)
    return sb3.SAC("MlpPolicy", env, buffer_size=100, learning_starts=10, **kwargs)


def test_training_checkpoint_interrupted_keeps_the_last_complete_one(tmp_path, monkeypatch):
    from baselines.rl.callbacks import latest_checkpoint, save_checkpoint

    model = _tiny_model("PPO")
    save_checkpoint(model, tmp_path, 100)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    INTERRUPTIONS["ctrl-c before rename"](monkeypatch)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(model, tmp_path, 200)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    assert latest_checkpoint(tmp_path)["timesteps"] == 100


def test_replay_buffer_checkpoint_interrupted_leaves_no_temporary(tmp_path, monkeypatch):
    from baselines.rl import callbacks

    model = _tiny_model("SAC")
    callbacks.save_checkpoint(model, tmp_path, 100)
    monkeypatch.setattr(callbacks, "os", _FailingOs("replace", Interrupted()))
    with pytest.raises(Interrupted):
        callbacks.save_checkpoint(model, tmp_path, 200)
    assert leftovers(tmp_path) == []
    assert callbacks.latest_checkpoint(tmp_path)["timesteps"] == 100


# ------------------------------------------------------------------------------ no bypass
#: Calls that write a file when their first argument is a path rather than an in-memory buffer.
_WRITERS = {"savefig", "save", "save_replay_buffer", "savez", "savez_compressed", "dump", "ZipFile"}
_HELPER = REPO / "lucontrol_env" / "io.py"
_BUILDER = REPO / "lucontrol_env" / "data" / "build_tables.py"


#: Known bypasses (file, call), each with its reason (an xfail test below, or the comment).
_KNOWN = {
    ("baselines/rl/callbacks.py", "save_replay_buffer"),
    # The first-run marker is created exclusively ("x") so that one process says it compiles: an
    # atomic rename would let two processes both create it. It holds no result.
    ("lucontrol_env/_numba_cache.py", "open"),
}


def _direct_writes(path: Path) -> list[str]:
    """``file:line:call`` of each write in ``path`` that bypasses the atomic helpers."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for func in [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.Module))]:
        buffers = {
            t.id
            for n in ast.walk(func)
            if isinstance(n, ast.Assign)
            and isinstance(n.value, ast.Call)
            and getattr(n.value.func, "attr", getattr(n.value.func, "id", "")) == "BytesIO"
            for t in n.targets
            if isinstance(t, ast.Name)
        }
        for node in ast.walk(func):
            if not isinstance(node, ast.Call):
                continue
            name = getattr(node.func, "attr", getattr(node.func, "id", ""))
            rel = str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)
            if (rel, name) in _KNOWN:
                continue
            where = f"{rel}:{node.lineno}:{name}"
            if name in ("write_text", "write_bytes"):
                found.append(where)
            elif name == "open":
                mode = node.args[1] if len(node.args) > 1 else None
                for kw in node.keywords:
                    if kw.arg == "mode":
                        mode = kw.value
                if isinstance(mode, ast.Constant) and set(str(mode.value)) & set("wax+"):
                    found.append(where)
            elif name in _WRITERS and node.args:
                first = node.args[0]
                if name == "dump":  # json.dump / pickle.dump(obj, file)
                    first = node.args[1] if len(node.args) > 1 else first
                if name == "ZipFile":
                    mode = node.args[1] if len(node.args) > 1 else None
                    if not (isinstance(mode, ast.Constant) and set(str(mode.value)) & set("wax")):
                        continue
                if not (isinstance(first, ast.Name) and first.id in buffers):
                    found.append(where)
    return sorted(set(found))


def _sources() -> list[Path]:
    roots = [REPO / "lucontrol_env", REPO / "baselines", REPO / "benchmarks"]
    return sorted(p for r in roots for p in r.rglob("*.py") if p not in (_HELPER, _BUILDER))


def test_the_scan_finds_a_direct_write(tmp_path):
    bad = tmp_path / "probe.py"
    bad.write_text(
        "import io, json\n"
        "def f(p, fig):\n"
        "    buf = io.BytesIO()\n"
        "    fig.savefig(buf)\n"  # fine: in memory
        "    fig.savefig(p)\n"  # direct
        "    open(p, 'w').write('x')\n"  # direct
        "    json.dump({}, open(p, 'w'))\n"  # direct
        "    open(p).read()\n"  # reading is fine
    )
    assert [w.split(":")[-2:] for w in _direct_writes(bad)] == [
        ["5", "savefig"],
        ["6", "open"],
        ["7", "dump"],
        ["7", "open"],
    ]


def test_every_file_the_code_writes_goes_through_the_atomic_helpers():
    direct = [w for p in _sources() for w in _direct_writes(p)]
    assert direct == [], "write these through lucontrol_env.io.atomic_write_*"


def test_table_builder_writes_atomically():
    assert _direct_writes(_BUILDER) == []
