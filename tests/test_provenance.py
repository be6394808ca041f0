"""The stamp results carry: the package version and the airframe tables' SHA-256."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import pytest

import lucontrol_env
from lucontrol_env.model.airframe import TABLES_FILE, file_sha256
from lucontrol_env.model.provenance import (
    OtherModelWarning,
    model_stamp,
    stamp_mismatch,
    warn_if_other_model,
)

ROOT = Path(__file__).resolve().parent.parent


def test_version_matches_pyproject():
    found = re.search(r'^version = "([^"]+)"', (ROOT / "pyproject.toml").read_text(), re.M)
    assert found is not None
    assert lucontrol_env.__version__ == found.group(1)
    assert model_stamp()["lucontrol_version"] == found.group(1)


def test_stamp_names_the_shipped_tables():
    assert model_stamp()["tables_sha256"] == file_sha256(TABLES_FILE)


def test_same_stamp_passes_and_other_tables_warn_naming_both():
    here = model_stamp()
    assert stamp_mismatch(here, "result") is None
    other = {**here, "tables_sha256": "0123456789ab" + "0" * 52}
    note = stamp_mismatch(other, "agent x")
    assert note is not None and "0123456789ab" in note and here["tables_sha256"][:12] in note
    assert "\n" not in note
    with pytest.warns(OtherModelWarning, match="agent x"):
        assert warn_if_other_model(other, "agent x")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not warn_if_other_model(here, "agent x")


def test_missing_stamp_and_other_version_are_noted():
    assert "records no tables_sha256" in stamp_mismatch({}, "old result")
    other = {**model_stamp(), "lucontrol_version": "0.0.1"}
    assert "0.0.1" in stamp_mismatch(other, "result")
