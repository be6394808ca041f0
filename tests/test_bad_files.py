"""Corrupted or misplaced airframe table and climb reference files are refused with an error
that names the problem (each file is checked against the hash in its manifest), a good copy
round-trips, and a reference object with wrong shapes, values or times is refused.
"""

from __future__ import annotations

import hashlib
import io
import json
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from lucontrol_env.model.airframe import MANIFEST_FILE, TABLES_FILE, TableFileError, load_airframe
from lucontrol_env.model.integrate import simulate
from lucontrol_env.tasks import climb_data
from lucontrol_env.tasks.climb_data import load_climb_reference, save_climb_reference, tabulate

REPO = Path(__file__).resolve().parents[1]
ENV = "LuChallenge1-v0"
NAN, INF = float("nan"), float("inf")


def make(env_id: str = ENV, **kwargs):
    return gym.make(env_id, **kwargs).unwrapped


# ------------------------------------------------------------------------------ airframe tables
@pytest.fixture()
def table_copy(tmp_path):
    tables, manifest = tmp_path / "tables.npz", tmp_path / "manifest.json"
    shutil.copy(TABLES_FILE, tables)
    shutil.copy(MANIFEST_FILE, manifest)
    return tables, manifest


def _rewrite_npz(npz: Path, manifest: Path, edit) -> None:
    """Edit the arrays of a table or reference file, save them, and record the new hash in its
    manifest (a consistent but wrong file)."""
    with np.load(npz) as data:
        arrays = {k: data[k] for k in data.files}
    edit(arrays)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    npz.write_bytes(buf.getvalue())
    m = json.loads(manifest.read_text())
    m["npz_sha256"] = hashlib.sha256(buf.getvalue()).hexdigest()
    manifest.write_text(json.dumps(m))


def _edit_manifest(manifest: Path, edit) -> None:
    m = json.loads(manifest.read_text())
    edit(m)
    manifest.write_text(json.dumps(m))


def test_table_copy_loads(table_copy):
    af = load_airframe(*table_copy)
    assert af.tables_sha256 == load_airframe().tables_sha256


def _flip_middle_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


TABLE_FAULTS = {
    "npz byte flipped": (lambda t, m: _flip_middle_byte(t), r"do not match the manifest hash"),
    "npz truncated": (
        lambda t, m: t.write_bytes(t.read_bytes()[:1000]),
        r"do not match the manifest hash.*regenerate",
    ),
    "npz missing": (lambda t, m: t.unlink(), r"airframe tables not found"),
    "manifest missing": (lambda t, m: m.unlink(), r"airframe manifest not found"),
    "manifest truncated": (
        lambda t, m: m.write_text(m.read_text()[:100]),
        r"is not valid JSON",
    ),
    "manifest binary": (lambda t, m: m.write_bytes(b"\xff\xfe\x00garbage"), r"is not valid JSON"),
    "manifest a list": (lambda t, m: m.write_text("[1, 2]"), r"must hold a JSON object"),
    "other format version": (
        lambda t, m: _edit_manifest(m, lambda d: d.update(format_version=99)),
        r"format_version 99.*reads format_version 1",
    ),
    "no parameters": (
        lambda t, m: _edit_manifest(m, lambda d: d.pop("parameters")),
        r"no 'parameters' object",
    ),
    "parameter missing": (
        lambda t, m: _edit_manifest(m, lambda d: d["parameters"].pop("mac_ft")),
        r"lacks the parameters \['mac_ft'\]",
    ),
    "negative weight": (
        lambda t, m: _edit_manifest(m, lambda d: d["parameters"].update(weight_lbf=-45000.0)),
        r"weight_lbf must be positive",
    ),
    "weight not a number": (
        lambda t, m: _edit_manifest(m, lambda d: d["parameters"].update(weight_lbf="heavy")),
        r"weight_lbf must be a finite number",
    ),
    "limits reversed": (
        lambda t, m: _edit_manifest(m, lambda d: d["parameters"].update(throttle_min_deg=200.0)),
        r"throttle_min_deg \(200\) must be below throttle_max_deg",
    ),
    "key missing": (
        lambda t, m: _rewrite_npz(t, m, lambda a: a.pop("cm")),
        r"lack the keys \['cm'\]",
    ),
    "table misshapen": (
        lambda t, m: _rewrite_npz(t, m, lambda a: a.update(cl=a["cl"][:-1])),
        r"'cl' has shape .* need",
    ),
    "grid descending": (
        lambda t, m: _rewrite_npz(t, m, lambda a: a.update(mach=a["mach"][::-1].copy())),
        r"grid 'mach' must be 1-D, finite and strictly ascending",
    ),
    "NaN in a table": (
        lambda t, m: _rewrite_npz(t, m, lambda a: a["cd"].__setitem__((0, 0, 0), np.nan)),
        r"'cd' holds NaN or infinity",
    ),
}


@pytest.mark.parametrize("fault", list(TABLE_FAULTS))
def test_corrupted_table_files_are_refused_naming_the_problem(table_copy, fault):
    corrupt, match = TABLE_FAULTS[fault]
    corrupt(*table_copy)
    with pytest.raises(TableFileError, match=match):
        load_airframe(*table_copy)


def test_table_paths_that_are_directories(table_copy, tmp_path):
    tables, manifest = table_copy
    with pytest.raises(TableFileError, match="airframe tables not found"):
        load_airframe(tmp_path, manifest)
    with pytest.raises(TableFileError, match="airframe manifest not found"):
        load_airframe(tables, tmp_path)


def test_table_file_that_is_not_an_npz_but_matches_its_hash(table_copy):
    tables, manifest = table_copy
    tables.write_bytes(b"this is not an npz archive")
    _edit_manifest(
        manifest, lambda d: d.update(npz_sha256=hashlib.sha256(tables.read_bytes()).hexdigest())
    )
    with pytest.raises(TableFileError, match=r"cannot be read as an npz archive"):
        load_airframe(tables, manifest)


# ------------------------------------------------------------------------------ climb reference
@pytest.fixture(scope="module")
def small_reference():
    """A 2 s flight of the run-time model from Challenge 1's trim, tabulated like the climb."""
    af = load_airframe()
    base = make()
    controls = np.tile(base.reference.initial_control, (101, 1))
    states = simulate(af.arrays, base.reference.initial_state, controls[:-1], 0.02)
    return tabulate(states, controls, 0.02, af, name="test-climb")


@pytest.fixture()
def reference_files(tmp_path, small_reference):
    return save_climb_reference(small_reference, tmp_path / "climb.npz")


def test_reference_round_trip(reference_files, small_reference):
    ref = load_climb_reference(reference_files[0])
    np.testing.assert_array_equal(ref.state, small_reference.state)
    np.testing.assert_array_equal(ref.control, small_reference.control)
    assert ref.dt_s == small_reference.dt_s


def test_reference_with_a_manifest_of_another_name(tmp_path, small_reference):
    npz, manifest = save_climb_reference(
        small_reference, tmp_path / "climb.npz", tmp_path / "climb-manifest.json"
    )
    ref = load_climb_reference(npz, manifest)
    np.testing.assert_array_equal(ref.state, small_reference.state)
    with pytest.raises(TableFileError, match="not found"):
        load_climb_reference(npz)  # the default manifest name does not exist
    with pytest.raises(TableFileError, match="not found"):
        load_climb_reference(tmp_path, manifest)  # a directory


REFERENCE_FAULTS = {
    "npz byte flipped": (lambda n, m: _flip_middle_byte(n), r"does not match its manifest hash"),
    "npz truncated": (
        lambda n, m: n.write_bytes(n.read_bytes()[:200]),
        r"does not match its manifest hash",
    ),
    "npz missing": (lambda n, m: n.unlink(), r"climb reference not found.*lucontrol trajopt"),
    "manifest missing": (lambda n, m: m.unlink(), r"climb reference not found"),
    "manifest truncated": (lambda n, m: m.write_text(m.read_text()[:50]), r"not valid JSON"),
    "manifest binary": (lambda n, m: m.write_bytes(b"\xff\xfe\x00"), r"not valid JSON"),
    "manifest a list": (lambda n, m: m.write_text("[]"), r"must be a JSON object"),
    "other format version": (
        lambda n, m: _edit_manifest(m, lambda d: d.update(format_version=2)),
        r"format_version 2; this version reads 1",
    ),
    "built on other tables": (
        lambda n, m: _edit_manifest(m, lambda d: d["metadata"].update(tables_sha256="0" * 64)),
        r"built on other airframe tables",
    ),
    "array missing": (
        lambda n, m: _rewrite_npz(n, m, lambda a: a.pop("control")),
        r"lacks the arrays \['control'\]",
    ),
    "state misshapen": (
        lambda n, m: _rewrite_npz(n, m, lambda a: a.update(state=a["state"][:, :5])),
        r"'state' has shape",
    ),
    "controls short": (
        lambda n, m: _rewrite_npz(n, m, lambda a: a.update(control=a["control"][:-3])),
        r"'control' has shape",
    ),
    "one sample": (
        lambda n, m: _rewrite_npz(
            n, m, lambda a: a.update({k: a[k][:1] for k in a if k != "dt_s"})
        ),
        r"K >= 2",
    ),
    "NaN": (
        lambda n, m: _rewrite_npz(n, m, lambda a: a["state_dot"].__setitem__((3, 1), np.nan)),
        r"'state_dot' holds NaN",
    ),
    "zero dt": (
        lambda n, m: _rewrite_npz(n, m, lambda a: a.update(dt_s=np.array(0.0))),
        r"dt_s must be positive",
    ),
}


@pytest.mark.parametrize("fault", list(REFERENCE_FAULTS))
def test_corrupted_reference_files_are_refused_naming_the_problem(reference_files, fault):
    corrupt, match = REFERENCE_FAULTS[fault]
    corrupt(*reference_files)
    with pytest.raises(TableFileError, match=match):
        load_climb_reference(reference_files[0])


@pytest.mark.skipif(not climb_data.CLIMB_FILE.exists(), reason="climb reference not built yet")
def test_shipped_climb_reference_corrupted_copy_is_refused(tmp_path):
    npz, manifest = tmp_path / "climb.npz", tmp_path / "climb.json"
    shutil.copy(climb_data.CLIMB_FILE, npz)
    shutil.copy(climb_data.CLIMB_MANIFEST, manifest)
    assert load_climb_reference(npz).duration_s > 0
    _flip_middle_byte(npz)
    with pytest.raises(TableFileError, match="does not match its manifest hash"):
        load_climb_reference(npz)


def test_climb_env_without_its_reference_says_how_to_build_it(tmp_path, monkeypatch):
    monkeypatch.setattr(climb_data, "CLIMB_FILE", tmp_path / "absent.npz")
    monkeypatch.setattr(climb_data, "CLIMB_MANIFEST", tmp_path / "absent.json")
    climb_data._load_default.cache_clear()
    try:
        with pytest.raises(TableFileError, match=r"not found.*lucontrol trajopt"):
            gym.make("LuClimb-v0")
    finally:
        monkeypatch.undo()
        climb_data._load_default.cache_clear()


# ------------------------------------------------------------------------------ reference objects
def test_reference_time_nan_is_refused_not_read_out_of_bounds():
    ref = make().reference
    with pytest.raises(ValueError, match="reference time"):
        ref.at(NAN)
    s_end, _, _ = ref.at(INF)
    np.testing.assert_array_equal(s_end, ref.state[-1])


def _reference_fields(ref) -> dict:
    return {f: getattr(ref, f) for f in ref.__dataclass_fields__}


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        ({"dt_s": 0.0}, r"dt_s must be positive"),
        ({"dt_s": NAN}, r"dt_s must be positive"),
        ({"dt_s": "fast"}, r"dt_s must be a number"),
        ({"state": np.zeros((1, 6))}, r"state must have shape \(K, 6\), K >= 2"),
        ({"state": np.zeros((10, 5))}, r"state must have shape"),
        ({"state_dot": np.zeros((3, 6))}, r"state_dot must have shape"),
        ({"mask": np.ones(5)}, r"mask must have shape \(6,\)"),
        ({"control": np.zeros((4, 2))}, r"control must have shape"),
        ({"initial_control": np.zeros(3)}, r"initial_control must have shape \(2,\)"),
        ({"initial_state": np.full(6, np.nan)}, r"initial_state holds NaN"),
    ],
    ids=lambda v: str(v)[:40],
)
def test_a_reference_with_wrong_shapes_or_values_is_refused(edit, match):
    from lucontrol_env.tasks.references import Reference

    fields = _reference_fields(make().reference)
    fields["control"] = np.zeros((fields["state"].shape[0], 2))
    fields.update(edit)
    with pytest.raises(ValueError, match=match):
        Reference(**fields)
