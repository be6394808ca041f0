"""The leaderboard on a tiny configuration: deterministic, crashes rank last, n/a is explained."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import numpy as np
import pytest

from benchmarks.cli import main
from benchmarks.leaderboard.config import LeaderboardConfig
from benchmarks.leaderboard.report import markdown, public, write_outputs
from benchmarks.leaderboard.runner import run_leaderboard
from benchmarks.leaderboard.scoring import rank


class NoseDownPolicy:
    """Full nose-down stabilator, idle throttle: crashes or departs."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        action = np.tile(np.array([1.0, -1.0], dtype=np.float32), (*obs.shape[:-1], 1))
        return action, state


class SingleOnlyPolicy:
    """Accepts one observation at a time only (the leaderboard must fall back)."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        if obs.ndim != 1:
            raise ValueError("one observation at a time")
        return obs[36:38].copy(), state


NOSE_DOWN = NoseDownPolicy()
SINGLE_ONLY = SingleOnlyPolicy()
TINY = dict(suites=("challenge",), max_cases=2, mc_n=0, workers=1)


def _numbers(result) -> str:
    """The result as JSON, without the wall-clock compute times (which vary run to run)."""
    return json.dumps({k: v for k, v in public(result).items() if k != "compute"}, sort_keys=True)


@pytest.fixture(scope="module")
def tiny_result():
    cfg = LeaderboardConfig(
        entries=("trim-hold", "test_leaderboard:NOSE_DOWN", "open-loop"), **TINY
    )
    return run_leaderboard(cfg, progress=False)


def test_same_numbers_twice(tiny_result):
    cfg = LeaderboardConfig(
        entries=("trim-hold", "test_leaderboard:NOSE_DOWN", "open-loop"), **TINY
    )
    again = run_leaderboard(cfg, progress=False)
    assert _numbers(again) == _numbers(tiny_result)


def test_compute_time_per_control_step_is_recorded_and_printed(tiny_result):
    compute = tiny_result["compute"]
    # open-loop cannot fly the Challenge tasks (n/a): it has no time to report.
    assert set(compute) == {"trim-hold", "test_leaderboard:NOSE_DOWN"}
    for name, c in compute.items():
        assert c["policy_ms_per_step"] > 0.0, name
        # The 99th percentile of single steps is at least their median (here: of the calls).
        assert c["policy_ms_p99"] >= 0.5 * c["policy_ms_per_step"] > 0.0, name
    # trim-hold flies both Challenge cases to their 60 s end at 0.02 s: 2 x 3,000 steps.
    assert compute["trim-hold"]["control_steps"] == 6000
    assert "### Compute per control step" in markdown(tiny_result)
    assert "| 99th percentile, ms |" in markdown(tiny_result)


def test_crashes_rank_below_every_finished_flight(tiny_result):
    by_name = {e["name"]: e for e in tiny_result["entries"]}
    crash = by_name["test_leaderboard:NOSE_DOWN"]["suites"]["challenge"]
    assert crash["n_failed"] == crash["n_cases"] == 2
    assert np.isfinite(crash["E_bar_ft"]) and np.isfinite(crash["E_max_ft"])
    hold = by_name["trim-hold"]["suites"]["challenge"]
    assert hold["n_failed"] == 0
    assert tiny_result["ranking"]["challenge"] == ["trim-hold", "test_leaderboard:NOSE_DOWN"]
    # Overall: mean per-suite rank, an n/a suite counting as one below the last.
    assert tiny_result["ranking"]["overall"] == [
        "trim-hold", "test_leaderboard:NOSE_DOWN", "open-loop"
    ]  # fmt: skip


def test_ranking_puts_failures_last_even_with_smaller_errors():
    def entry(name, failed, e_bar):
        s = {"status": "ok", "n_failed": failed, "E_bar_ft": e_bar, "E_max_ft": e_bar}
        return {"name": name, "suites": {"table1": s}}

    ranking = rank([entry("a", 1, 1.0), entry("b", 0, 500.0), entry("c", 0, 50.0)], ("table1",))
    assert ranking["table1"] == ["c", "b", "a"]


def test_entries_that_cannot_fly_a_suite_are_na_with_a_reason(tiny_result):
    by_name = {e["name"]: e for e in tiny_result["entries"]}
    s = by_name["open-loop"]["suites"]["challenge"]
    assert s["status"] == "n/a" and "u*" in s["reason"]
    assert "n/a" in markdown(tiny_result)


def test_policies_without_batches_still_fly():
    cfg = LeaderboardConfig(entries=("test_leaderboard:SINGLE_ONLY", "trim-hold"), **TINY)
    result = run_leaderboard(cfg, progress=False)
    single, hold = (e["suites"]["challenge"] for e in result["entries"])
    assert single["status"] == "ok"
    assert single["E_bar_ft"] == pytest.approx(hold["E_bar_ft"], rel=1e-9)


def test_outputs_are_written(tiny_result, tmp_path):
    pytest.importorskip("matplotlib")
    paths = write_outputs(copy.deepcopy(tiny_result), tmp_path)  # it adds seed_stats
    names = {p.name for p in paths}
    assert {"LEADERBOARD.md", "leaderboard.json", "bar_challenge.png"} <= names
    assert "altitude_error_challenge.png" in names
    data = json.loads((tmp_path / "leaderboard.json").read_text())
    assert [e["name"] for e in data["entries"]] == [
        "trim-hold", "test_leaderboard:NOSE_DOWN", "open-loop"
    ]  # fmt: skip


def test_cli_json_lists_every_entry(tmp_path, capsys):
    code = main([
        "leaderboard", "--entries", "trim-hold", "open-loop", "--suites", "challenge",
        "--max-cases", "1", "--workers", "1", "--json", "--out", str(tmp_path), "--no-figures",
        "--no-progress",
    ])  # fmt: skip
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert [e["name"] for e in data["entries"]] == ["trim-hold", "open-loop"]
    assert (tmp_path / "LEADERBOARD.md").is_file()


@pytest.mark.parametrize("spec", ["no-such-policy", "nosuchmodule:thing", "missing_model.zip"])
def test_cli_bad_spec_is_one_line_exit_2(spec, tmp_path, capsys):
    code = main(["leaderboard", "--entries", spec, "--out", str(tmp_path), "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("lucontrol leaderboard: error:")


def test_bad_config_is_rejected():
    with pytest.raises(ValueError, match="unknown suites"):
        LeaderboardConfig(entries=("lu3",), suites=("table9",))
    with pytest.raises(ValueError, match="duplicate"):
        LeaderboardConfig(entries=("lu3", "lu3"))


@pytest.mark.slow
def test_process_pool_gives_the_same_numbers(tiny_result):
    cfg = LeaderboardConfig(
        entries=("trim-hold", "test_leaderboard:NOSE_DOWN", "open-loop"),
        **{**TINY, "workers": 2},
    )
    pooled = run_leaderboard(cfg, progress=False)
    assert _numbers(pooled) == _numbers(tiny_result)


def test_the_ranked_tables_notes_give_each_reason_once_and_every_na_cell_names_one():
    """The committed leaderboard's n/a notes: one per reason (the entry's name taken out), each
    listing its entries, and every n/a cell points at a note that names its entry."""
    root = Path(__file__).resolve().parents[1]
    result = json.loads((root / "docs" / "leaderboard" / "leaderboard.json").read_text())
    text = markdown(result)
    notes = dict(re.findall(r"^\[\^(\d+)\]: (.*)$", text, re.M))
    reasons = [n.rsplit(" (`", 1)[0] for n in notes.values()]
    assert notes and len(set(reasons)) == len(reasons)
    cells = 0
    for line in text.splitlines():
        row = re.match(r"\| \d+ \| `([^`]+)` \|", line)
        for k in re.findall(r"n/a\[\^(\d+)\]", line) if row else []:
            assert f"`{row.group(1)}`" in notes[k], (row.group(1), notes[k])
            cells += 1
    assert cells > len(notes)  # several cells share a note
