"""The shipped minimum-time-climb reference and LuClimb-v0 (issue: the climb to 50,000 ft)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from cli_run import run_lucontrol

import lucontrol_env  # noqa: F401
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.integrate import simulate
from lucontrol_env.model.state import IH
from lucontrol_env.tasks.climb_data import CLIMB_MANIFEST, load_climb_reference

DEG = np.pi / 180


@pytest.fixture(scope="module")
def reference():
    return load_climb_reference()


def test_time_to_climb_and_final_altitude(reference):
    # The sanity range is 80-200 s; the mesh-converged optimum on the shipped tables is
    # 59.4 s (tests/test_trajopt_climb.py pins that as a strict xfail with the cause).
    assert 50.0 <= reference.duration_s <= 200.0
    assert reference.state[-1, IH] == pytest.approx(50000.0, abs=50.0)
    np.testing.assert_allclose(reference.state[0], [400.0, 5 * DEG, 5 * DEG, 0.0, 0.0, 0.0])


def test_controls_within_limits_and_throttle_near_full(reference):
    af = load_airframe()
    u = reference.control
    assert np.all(u[:, 0] >= af.stabilator_min_deg * DEG - 1e-12)
    assert np.all(u[:, 0] <= af.stabilator_max_deg * DEG + 1e-12)
    assert np.all((u[:, 1] >= af.throttle_min_deg) & (u[:, 1] <= af.throttle_max_deg))
    # "near full afterburner over most of the climb": within 10 deg of the 135 deg stop 90 % of the time
    assert np.mean(u[:, 1] >= af.throttle_max_deg - 10.0) > 0.9


def test_states_are_the_run_time_model_under_the_stored_controls(reference):
    """Dynamic consistency: integrating the run-time model under the stored controls at the stored
    control interval reproduces the stored states."""
    af = load_airframe()
    dt = reference.dt_s
    replay = simulate(af.arrays, reference.state[0], reference.control[:-1], dt)
    assert np.max(np.abs(replay[:, IH] - reference.state[:, IH])) < 1e-6


def test_derivatives_are_consistent(reference):
    """s_dot integrates to s (trapezoid rule, to discretisation error)."""
    dt = reference.dt_s
    h = reference.state[:, IH]
    h_from_rate = h[0] + np.concatenate(
        [[0.0], np.cumsum(0.5 * (reference.state_dot[1:, IH] + reference.state_dot[:-1, IH]) * dt)]
    )
    assert np.max(np.abs(h_from_rate - h)) < 5.0


def test_manifest_records_provenance(reference):
    manifest = json.loads(CLIMB_MANIFEST.read_text())
    meta = manifest["metadata"]
    assert meta["tables_sha256"] == load_airframe().tables_sha256
    assert meta["optimiser"]["status"] == "Solve_Succeeded"
    assert meta["optimiser_final_time_s"] == pytest.approx(reference.duration_s, abs=0.05)


def test_open_loop_replay_tracks_from_zero_perturbation():
    p = run_lucontrol("fly", "LuClimb-v0", "--policy", "open-loop", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["finished"] and out["E_max_ft"] < 50.0


@pytest.mark.parametrize(
    "kwargs", [{}, {"wind": "paper"}, {"aero_scale": 0.7}, {"randomisation": "paper"}]
)
def test_climb_env_options_apply(kwargs):
    env = gym.make("LuClimb-v0", **kwargs)
    obs, info = env.reset(seed=1)
    assert np.all(np.isfinite(obs))
    assert env.unwrapped.max_episode_steps == int(
        np.ceil(env.unwrapped.reference.duration_s / 0.02 - 1e-9)
    )


@pytest.mark.slow
def test_regeneration_matches_the_shipped_final_time(tmp_path, reference):
    out = tmp_path / "climb.npz"
    p = run_lucontrol("trajopt", "--quiet", "--out", str(out), "--json", timeout=900)
    assert p.returncode == 0, p.stderr
    summary = json.loads(p.stdout)
    assert summary["final_time_s"] == pytest.approx(reference.duration_s, abs=0.05)
    assert summary["wall_time_s"] < 600
