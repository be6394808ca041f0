"""Every result file says which model it came from (``model_stamp()``: package version and the
airframe tables' SHA-256), and a stored result read back from other tables warns in one line."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest
from cli_run import run_lucontrol

import benchmarks.leaderboard.oracle_scores as oracle_scores
import lucontrol_env.registration as registration
from benchmarks.leaderboard.config import LeaderboardConfig
from benchmarks.leaderboard.report import write_outputs
from benchmarks.leaderboard.runner import run_leaderboard
from lucontrol_env.model.provenance import OtherModelWarning, model_stamp
from lucontrol_env.tasks.point_to_point_suite import load_bounds


@pytest.fixture(scope="module")
def board() -> dict:
    """A small leaderboard that flies a suite with oracle bounds."""
    cfg = LeaderboardConfig(entries=("lu1",), suites=("challenge",), max_cases=1, workers=1)
    return run_leaderboard(cfg, progress=False)


def test_montecarlo_result_file_is_stamped(tmp_path: Path) -> None:
    p = run_lucontrol("montecarlo", "--n", "2", "--out", str(tmp_path), "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads((tmp_path / "monte_carlo.json").read_text())["model"] == model_stamp()
    assert json.loads(p.stdout)["model"] == model_stamp()


def test_leaderboard_result_file_is_stamped(board: dict, tmp_path: Path) -> None:
    assert board["model"] == model_stamp()
    write_outputs(dict(board), tmp_path, figures=False)
    assert json.loads((tmp_path / "leaderboard.json").read_text())["model"] == model_stamp()


def test_oracle_bounds_from_other_tables_warn_in_one_line(
    board: dict, monkeypatch: pytest.MonkeyPatch
) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", OtherModelWarning)
        assert oracle_scores.oracle_summary(board)["status"] != "n/a"  # the shipped bounds: quiet
    other = {**load_bounds(), "tables_sha256": "0" * 64}
    monkeypatch.setattr(oracle_scores, "load_bounds", lambda: other)
    with pytest.warns(
        OtherModelWarning, match="stored oracle bounds .* made on tables 000000000000"
    ) as rec:
        oracle_scores.oracle_summary(board)
    assert all("\n" not in str(w.message) for w in rec)


def test_the_version_history_says_what_changed_in_the_model() -> None:
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    for text in (registration.__doc__ or "", readme):
        assert "Airframe v1" in text and "never released" in text
        assert "first release on" in text
    assert "v0 - first release" not in (registration.__doc__ or "")
