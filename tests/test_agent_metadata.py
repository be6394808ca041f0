"""An agent flies only with its metadata, checked: a zip without its JSON, a broken JSON, foreign
statistics are refused in one line; an agent from other tables flies with a one-line warning."""

from __future__ import annotations

import json
import pickle
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from cli_run import run_lucontrol  # noqa: E402

from baselines.pretrained import PRETRAINED_DIR, load_pretrained, pretrained_names  # noqa: E402
from baselines.sb3_loading import load_sb3_policy  # noqa: E402
from lucontrol_env.model.provenance import OtherModelWarning, model_stamp  # noqa: E402

AGENT = "ppo-climb-s0"
#: A short flight the agent's own env takes (the refusals come before any flight).
FLY = ["fly", "LuChallenge1-v0", "--json", "--policy"]


def _copy_agent(dest: Path, **changes: object) -> Path:
    """The shipped agent's files in ``dest`` with ``changes`` to its metadata (``None`` values
    kept as JSON null); returns the zip's path."""
    for suffix in (".zip", "_vecnormalize.pkl"):
        shutil.copy(PRETRAINED_DIR / f"{AGENT}{suffix}", dest / f"{AGENT}{suffix}")
    meta = json.loads((PRETRAINED_DIR / f"{AGENT}.json").read_text())
    meta.update(changes)
    (dest / f"{AGENT}.json").write_text(json.dumps(meta))
    return dest / f"{AGENT}.zip"


def _one_line_refusal(proc, fragment: str) -> str:
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(err) == 1, proc.stderr[-2000:]
    assert fragment in err[0], err[0]
    return err[0]


# ------------------------------------------------------------------ no metadata
def test_zip_without_its_json_is_refused_naming_the_file(tmp_path):
    path = _copy_agent(tmp_path)
    (tmp_path / f"{AGENT}.json").unlink()
    line = _one_line_refusal(run_lucontrol(*FLY, str(path)), f"no metadata {AGENT}.json beside it")
    assert "control_dt_s and action_transform" in line


def test_action_transform_null_for_an_incremental_agent_is_refused(tmp_path):
    path = _copy_agent(tmp_path, action_transform=None)
    _one_line_refusal(run_lucontrol(*FLY, str(path)), "action_transform is null but the agent")


@pytest.mark.parametrize("key", ["control_dt_s", "action_transform"])
def test_metadata_without_how_the_agent_acts_is_refused(tmp_path, key):
    path = _copy_agent(tmp_path)
    meta = json.loads(path.with_suffix(".json").read_text())
    del meta[key]
    meta["env_kwargs"].pop("control_dt_s", None)
    path.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=f"lacks {key}"):
        load_sb3_policy(path)


def test_metadata_given_in_the_api_flies_a_zip_without_its_json(tmp_path):
    path = _copy_agent(tmp_path)
    meta = json.loads(path.with_suffix(".json").read_text())
    path.with_suffix(".json").unlink()
    given = load_sb3_policy(path, metadata=meta)
    shipped = load_pretrained(AGENT)
    assert given.control_dt_s == shipped.control_dt_s == 0.1
    obs = np.random.default_rng(0).normal(size=(5, 40)).astype(np.float32)
    np.testing.assert_array_equal(given.predict(obs)[0], shipped.predict(obs)[0])


# ------------------------------------------------------------------ statistics that are not VecNormalize
@pytest.mark.parametrize("command", ["fly", "leaderboard"])
def test_statistics_that_are_not_vecnormalize_are_refused(tmp_path, command):
    path = _copy_agent(tmp_path)
    stats = tmp_path / f"{AGENT}_vecnormalize.pkl"
    stats.write_bytes(pickle.dumps({"mean": [0.0] * 40, "var": [1.0] * 40}))
    if command == "fly":
        proc = run_lucontrol(*FLY, str(path))
    else:
        out = tmp_path / "lb"
        proc = run_lucontrol(
            "leaderboard", "--entries", str(path), "--suites", "challenge", "--max-cases", "1",
            "--workers", "1", "--no-progress", "--no-figures", "--out", str(out),
        )  # fmt: skip
        assert not out.exists()
    _one_line_refusal(proc, "holds a builtins.dict, not the VecNormalize statistics")


# ------------------------------------------------------------------ values in the metadata
@pytest.mark.parametrize(
    ("changes", "fragment"),
    [
        ({"action_transform": {"kind": "incremental", "gain": -1e9}}, "gain must be within (0, 2]"),
        ({"action_transform": {"kind": "incremental", "gain": True}}, "gain must be a number"),
        ({"action_transform": {"kind": "absolute"}}, "unknown action_transform"),
        ({"env_id": "CartPole-v1"}, "env_id 'CartPole-v1' in its metadata is not a LuControl env"),
        ({"env_ids": ["LuClimb-v0", "CartPole-v1"]}, "'CartPole-v1'"),
        ({"normalize": "yes"}, "normalize must be null (no VecNormalize) or a mapping"),
        ({"control_dt_s": -0.1}, "control_dt_s in its metadata must be in (0, 1] s"),
        ({"algo": "dqn"}, "algo 'dqn' in its metadata; allowed: ppo"),
        ({"tables_sha256": "abc"}, "tables_sha256 must be 64 hexadecimal digits"),
        ({"lucontrol_version": 1}, "lucontrol_version must be a version string"),
    ],
    ids=lambda v: next(iter(v)) if isinstance(v, dict) else None,
)
def test_bad_metadata_is_refused_in_one_line(tmp_path, changes, fragment):
    path = _copy_agent(tmp_path, **changes)
    with pytest.raises(ValueError) as caught:
        load_sb3_policy(path)
    assert fragment in str(caught.value) and "\n" not in str(caught.value)


def test_bad_gain_is_refused_by_fly(tmp_path):
    path = _copy_agent(tmp_path, action_transform={"kind": "incremental", "gain": -1e9})
    _one_line_refusal(
        run_lucontrol(*FLY, str(path)), "gain must be within (0, 2]; got -1000000000.0"
    )


# ------------------------------------------------------------------ another aircraft model
def test_agent_from_other_tables_flies_with_a_warning_naming_both(tmp_path):
    other = "0123456789ab" + "0" * 52
    path = _copy_agent(tmp_path, tables_sha256=other)
    proc = run_lucontrol(*FLY, str(path))
    assert proc.returncode == 0, proc.stderr[-2000:]
    warned = [line for line in proc.stderr.splitlines() if "warning" in line]
    assert len(warned) == 1, proc.stderr[-2000:]
    assert "0123456789ab" in warned[0] and model_stamp()["tables_sha256"][:12] in warned[0]
    assert np.isfinite(json.loads(proc.stdout)["E_bar_ft"])


def test_leaderboard_ranks_an_agent_from_other_tables_with_one_warning_and_a_note(tmp_path):
    other = "0123456789ab" + "0" * 52
    path = _copy_agent(tmp_path, tables_sha256=other)
    out = tmp_path / "lb"
    proc = run_lucontrol(
        "leaderboard", "--entries", str(path), "--suites", "challenge", "--max-cases", "1",
        "--workers", "2", "--no-progress", "--no-figures", "--out", str(out),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    warned = [line for line in proc.stderr.splitlines() if "0123456789ab" in line]
    assert len(warned) == 1 and warned[0].startswith("lucontrol leaderboard: warning:"), proc.stderr
    entries = json.loads((out / "leaderboard.json").read_text())["entries"]
    notes = [e.get("other_model") for e in entries]
    assert notes == [warned[0].split("warning: ", 1)[1]]


def test_agent_from_another_version_warns_naming_both(tmp_path):
    path = _copy_agent(tmp_path, lucontrol_version="0.0.1")
    with pytest.warns(OtherModelWarning, match="0.0.1.*" + model_stamp()["lucontrol_version"]):
        load_sb3_policy(path)


@pytest.mark.parametrize("name", pretrained_names())
def test_shipped_agents_without_a_version_key_load_without_a_warning(name):
    """The shipped agents record their tables (these) but predate the version key."""
    meta = json.loads((PRETRAINED_DIR / f"{name}.json").read_text())
    assert meta["tables_sha256"] == model_stamp()["tables_sha256"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", OtherModelWarning)
        policy = load_pretrained(name)
    assert policy.control_dt_s == meta["control_dt_s"]
    assert policy.increment_gain == meta["action_transform"]["gain"]
