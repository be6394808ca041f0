"""The ``lucontrol`` command as a user calls it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_run import run_lucontrol


def test_trim_json():
    p = run_lucontrol("trim", "--altitude-ft", "9800", "--mach", "0.5", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["feasible"] is True
    assert 3.0 <= out["alpha_deg"] <= 8.0


def test_envelope_json():
    p = run_lucontrol("envelope", "--json")
    assert p.returncode == 0, p.stderr
    json.loads(p.stdout)


def test_fly_trim_hold_prints_finite_metrics():
    p = run_lucontrol("fly", "LuChallenge1-v0", "--policy", "trim-hold", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert np.isfinite(out["E_max_ft"]) and np.isfinite(out["E_bar_ft"])


@pytest.mark.parametrize(
    "args",
    [
        ("trim", "--altitude-ft", "abc", "--mach", "0.5"),
        ("trim", "--altitude-ft", "9800", "--mach", "5"),
        ("fly", "LuNothing-v0", "--policy", "random"),
        ("fly", "LuChallenge1-v0", "--policy", "no-such-policy"),
        ("fly", "LuChallenge1-v0", "--policy", "no_such_module:thing"),
        ("fly", "LuChallenge1-v0", "--policy", "random", "--perturb", "speed=3"),
        ("fly", "LuChallenge1-v0", "--policy", "random", "--perturb", "velocity_fps"),
        ("fly", "LuChallenge1-v0", "--policy", "random", "--wind", "storm"),
        ("fly", "LuChallenge1-v0", "--policy", "random", "--control-dt-s", "-1"),
        ("nonsense",),
    ],
)
def test_bad_arguments_exit_2_with_one_line(args):
    p = run_lucontrol(*args)
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_policy_spec_naming_a_class_builds_an_instance():
    from baselines.registry import make_policy
    from baselines.simple import TrimHoldPolicy

    policy = make_policy("baselines.simple:TrimHoldPolicy", "LuChallenge1-v0")
    assert isinstance(policy, TrimHoldPolicy)


def test_bench_quick_reports_the_step_time_split():
    proc = run_lucontrol("bench", "--quick", "--seconds", "0.05", "--json")
    assert proc.returncode == 0, proc.stderr
    split = json.loads(proc.stdout)["step_split"]
    single = split["single"]
    assert single["compiled_us"] > 0 and single["env_python_us"] > 0
    parts = single["compiled_us"] + single["env_python_us"] + single["wrappers_us"]
    assert parts == pytest.approx(single["step_us"], rel=1e-9)
    assert [v["n_envs"] for v in split["vector"]] == [1, 8]
    for v in split["vector"]:
        assert v["compiled_us"] > 0
        assert v["compiled_us"] + v["python_us"] == pytest.approx(v["step_us"], rel=1e-9)
        assert v["step_with_info_us"] == pytest.approx(v["step_us"] + v["info_us"], rel=1e-9)
    text = run_lucontrol("bench", "--quick", "--seconds", "0.05")
    assert text.returncode == 0 and "vector env N=8" in text.stdout, text.stderr
