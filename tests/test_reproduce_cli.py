"""The command line: ``lucontrol fly ... --policy lu3 --json`` and ``lucontrol reproduce --quick``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from cli_run import run_lucontrol

from benchmarks.reproduction.flights import CONTROL_DT_S
from lucontrol_env.model.provenance import model_stamp
from lucontrol_env.tasks.suites import SUITES, monte_carlo, suite

ROOT = Path(__file__).resolve().parents[1]


def test_fly_lu3_json() -> None:
    p = run_lucontrol("fly", "LuChallenge1-v0", "--policy", "lu3", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["policy"] == "lu3" and out["finished"]
    assert out["E_max_ft"] >= 0.0


def test_fly_open_loop_without_controls_is_a_clear_error() -> None:
    p = run_lucontrol("fly", "LuChallenge1-v0", "--policy", "open-loop")
    assert p.returncode == 2
    assert "no stored controls" in p.stderr


def test_reproduce_quick(tmp_path: Path) -> None:
    p = run_lucontrol("reproduce", "--quick", "--out", str(tmp_path), "--json", "--workers", "2")
    assert p.returncode == 0, p.stderr
    data = json.loads(p.stdout)
    assert {c["claim"] for c in data["claims"]}
    assert (tmp_path / "REPRODUCTION.md").read_text().startswith("# Reproduction")
    full = json.loads((tmp_path / "reproduction.json").read_text())
    assert full["control_dt_s"] == CONTROL_DT_S and full["halving_check"]["n_flights"] > 0
    assert any(f.endswith(".png") for f in full["figures"])
    assert full["model"] == model_stamp()  # the result says which model it came from


@pytest.mark.parametrize("value", ["0", "-0.02", "0.0005", "0.5", "nan"])
def test_reproduce_rejects_a_bad_control_interval(tmp_path: Path, value: str) -> None:
    p = run_lucontrol("reproduce", "--quick", "--out", str(tmp_path), f"--control-dt-s={value}")
    assert p.returncode == 2
    assert "control_dt_s must be in [0.001, 0.1] s" in p.stderr
    assert not any(tmp_path.iterdir())


def test_reproduce_quick_at_100_hz(tmp_path: Path) -> None:
    p = run_lucontrol(
        "reproduce", "--quick", "--out", str(tmp_path), "--json", "--control-dt-s", "0.01"
    )
    assert p.returncode == 0, p.stderr
    full = json.loads((tmp_path / "reproduction.json").read_text())
    assert full["control_dt_s"] == 0.01
    assert {f["control_dt_s"] for f in full["flights"]} == {0.01, 0.005}


def test_suites() -> None:
    assert len(suite("table1")) == 9 and len(suite("table2")) == 8
    assert [c.aero_scale for c in SUITES["robustness"]] == [1.0, 1.3, 0.7]
    a, b = monte_carlo(20, seed=5), monte_carlo(20, seed=5)
    assert a == b
    for c in a:
        assert (
            abs(c.perturbation["velocity_fps"]) <= 80 and 0 <= c.perturbation["altitude_ft"] <= 1000
        )
        assert 0.7 <= c.aero_scale <= 1.3
    with pytest.raises(ValueError, match="unknown suite"):
        suite("nope")
