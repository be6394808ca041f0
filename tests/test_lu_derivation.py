"""The Lu laws are what the paper derives: closed forms equal numerical minimisers of the
predicted J (written independently from Eqs. 4-8 / 24), B equals the model's control sensitivity,
the box QP equals a brute-force box minimiser, and Controller II's Delta is a true minimiser."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from scipy.optimize import minimize

import lucontrol_env  # noqa: F401
from baselines import lu_law
from baselines.lu import make_controller
from baselines.lu_model import W_B0, W_U, W_X, new_work, prepare_terms
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.dynamics import state_derivative_nominal
from lucontrol_env.sim.observation import decode_observation

AF = load_airframe()
LOWER, UPPER = AF.control_lower, AF.control_upper


def _random_observations(n: int, seed: int) -> list[np.ndarray]:
    """Observations of LuChallenge1-v0 along a lu3 flight, with random state offsets."""
    env = gym.make("LuChallenge1-v0")
    pol = make_controller("lu3", "LuChallenge1-v0", env)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n * 5):
        action, _ = pol.predict(obs)
        obs, *_ = env.step(action)
        if k % 5 == 0:
            o = obs.copy()
            o[:6] *= 1.0 + 0.002 * rng.standard_normal(6).astype(np.float32)
            out.append(o)
    return out


def _predicted_cost(obs: np.ndarray, u: np.ndarray, delta: float, q: np.ndarray, law: str) -> float:
    """J of Eq. 6 (law I) or Eq. 24 (III), from the Taylor predictions Eqs. 4, 5, 7, 8 written
    directly: f2(x) + B u as the model's own x_dot at u (affine inside the cell), F11 f1 + F12 x2_dot
    by finite differences of f1."""
    d = decode_observation(obs)
    x, sd, sdd, mask = d.state, d.reference_dot, d.reference_ddot, d.mask
    e = d.error
    i1, i2 = [2, 4, 5], [0, 1, 3]

    def f1(z):
        g = z[2] - z[1]
        return np.array([z[3], z[0] * np.sin(g), z[0] * np.cos(g)])

    xdot = state_derivative_nominal(AF, x, u)
    eps = 1e-6
    x1ddot = (f1(x + eps * xdot) - f1(x - eps * xdot)) / (2 * eps)  # d f1 / dt along x_dot
    e1 = e[i1]
    e1dot = (f1(x) - sd[i1]) * mask[i1]
    e1_next = e1 + delta * e1dot + 0.5 * delta**2 * (x1ddot - sdd[i1])
    e1dot_next = e1dot + delta * (x1ddot - sdd[i1])
    e2_next = e[i2] + delta * (xdot[i2] - sd[i2])
    m1, m2 = mask[i1], mask[i2]
    if law == "I":
        return 0.5 * np.sum(q[0] * m1 * e1_next**2) + 0.5 * delta**2 * np.sum(
            q[1] * m2 * e2_next**2
        )
    return (
        0.5 * np.sum(q[0] * m1 * e1_next**2)
        + 0.5 * np.sum(q[1] * m1 * e1dot_next**2)
        + 0.5 * np.sum(q[2] * m2 * e2_next**2)
    )


def test_b_is_the_models_control_sensitivity() -> None:
    for obs in _random_observations(5, 1):
        w = new_work()
        assert prepare_terms(AF.arrays, obs.astype(np.float64), LOWER, UPPER, w)
        x, u = w[W_X, :6].copy(), w[W_U, :2].copy()
        f0 = state_derivative_nominal(AF, x, u)
        for j, h in ((0, 1e-7), (1, 1e-5)):
            up = u.copy()
            up[j] += h
            fd = (state_derivative_nominal(AF, x, up) - f0)[[0, 1, 3]] / h
            np.testing.assert_allclose(w[W_B0 + j, :3], fd, rtol=1e-4, atol=1e-9)


def _same_cell(grid: np.ndarray, a: float, b: float) -> bool:
    return int(np.searchsorted(grid, a, side="right")) == int(
        np.searchsorted(grid, b, side="right")
    )


@pytest.mark.parametrize(
    ("name", "law", "delta", "controlled"),
    [
        ("lu1", "I", 0.1, ("h", "theta")),
        ("lu1", "I", 2.0, ("h", "V", "theta")),
        ("lu3", "III", 1.0, ("h", "theta")),
        ("lu3", "III", 1.0, ("h", "V", "theta")),
    ],
)
def test_closed_form_equals_numerical_minimiser(
    name: str, law: str, delta: float, controlled: tuple[str, ...]
) -> None:
    """The closed form (Eq. 9 / Eq. 25 in increment form) is the minimiser of J written directly
    from the Taylor predictions, on random states near a flight of the model, whenever that
    minimiser lies inside the control box and the table cell of the current control (where the
    control-affine form is exact)."""
    from benchmarks.reproduction.flights import model_flight_reference
    from lucontrol_env.envs import LuFlightEnv

    env = LuFlightEnv(model_flight_reference(duration_s=20.0), control_dt_s=0.02)
    pol = make_controller(name, "LuClimb-v0", env, controlled=controlled, delta_s=delta)
    form = 1 if law == "III" else 0
    rng = np.random.default_rng(7)
    obs, _ = env.reset(seed=0)
    w = new_work()
    checked = 0
    for k in range(600):
        obs, *_ = env.step(pol.predict(obs)[0])
        if k % 10:
            continue
        o = obs.copy()
        o[:6] *= (1.0 + 1e-5 * rng.standard_normal(6)).astype(np.float32)
        o[24:30] += (1e-4 * rng.standard_normal(6) * o[30:36]).astype(np.float32)
        assert prepare_terms(AF.arrays, o.astype(np.float64), LOWER, UPPER, w)
        lu_law.build_quadratic(form, delta, w, pol.weights)
        _, _, f0, f1 = lu_law.solve_increment(w, LOWER, UPPER, lu_law.SAT_CLIP, 1e-12)
        u_prev = w[W_U, :2].copy()
        u_free = u_prev + np.array([f0, f1])
        inside = np.all(u_free > LOWER) and np.all(u_free < UPPER)
        cells = _same_cell(AF.arrays.stabilator_rad, u_prev[0], u_free[0]) and _same_cell(
            AF.arrays.throttle_deg, u_prev[1], u_free[1]
        )
        if not (inside and cells):
            continue
        scale = np.array([1e-4, 1e-2])
        res = minimize(
            lambda z, o=o, u=u_free, sc=scale: _predicted_cost(o, u + z * sc, delta, pol.weights, law),
            np.full(2, 0.5), method="Nelder-Mead",
            options={"xatol": 1e-8, "fatol": 1e-14, "maxiter": 4000},
        )  # fmt: skip
        j_law = _predicted_cost(o, u_free, delta, pol.weights, law)
        assert j_law <= res.fun * (1 + 1e-5) + 1e-12
        assert np.all(np.abs(res.x) < 1.0), res.x  # within 1e-4 rad, 0.01 deg of the law
        checked += 1
    assert checked >= 3


def test_box_qp_equals_brute_force() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = rng.standard_normal((2, 2))
        A = a @ a.T + 1e-3 * np.eye(2)
        c = 3 * rng.standard_normal(2)
        lo = -rng.uniform(0.1, 1.0, 2)
        hi = rng.uniform(0.1, 1.0, 2)
        z = np.array(
            lu_law.solve_box_qp(A[0, 0], A[0, 1], A[1, 1], c[0], c[1], lo[0], hi[0], lo[1], hi[1])
        )
        g0, g1 = np.meshgrid(np.linspace(lo[0], hi[0], 401), np.linspace(lo[1], hi[1], 401))
        vals = (
            0.5 * (A[0, 0] * g0**2 + 2 * A[0, 1] * g0 * g1 + A[1, 1] * g1**2)
            + c[0] * g0
            + c[1] * g1
        )
        qz = 0.5 * z @ A @ z + c @ z
        assert np.all(z >= lo - 1e-12) and np.all(z <= hi + 1e-12)
        assert qz <= vals.min() + 1e-12


def test_qp_never_worse_than_limiting_in_j() -> None:
    env = gym.make("LuChallenge3-v0")
    clip = make_controller("lu3", "LuChallenge3-v0", env)
    qp = make_controller("lu3-qp", "LuChallenge3-v0", env)
    obs, _ = env.reset(seed=0)
    w = new_work()
    for _ in range(100):
        obs, *_ = env.step(clip.predict(obs)[0])
        prepare_terms(AF.arrays, obs.astype(np.float64), LOWER, UPPER, w)
        lu_law.build_quadratic(1, 1.0, w, clip.weights)
        c0, c1, _, _ = lu_law.solve_increment(w, LOWER, UPPER, lu_law.SAT_CLIP, 1e-9)
        q0, q1, _, _ = lu_law.solve_increment(w, LOWER, UPPER, lu_law.SAT_QP, 1e-9)
        assert (
            lu_law.quadratic_cost(w, q0, q1)
            <= lu_law.quadratic_cost(w, c0, c1) * (1 + 1e-9) + 1e-12
        )
    assert qp.saturation == "qp"


def _tie_broken(w: np.ndarray, pol, d: float) -> float:
    p = pol.params
    return lu_law.tie_broken_cost(
        w, d, pol.weights, LOWER, UPPER, 0, p[lu_law.P_REG], p[lu_law.P_TIE]
    )


def test_controller_ii_delta_in_bounds_and_not_worse_than_fixed() -> None:
    env = gym.make("LuChallenge1-v0")
    pol = make_controller("lu2", "LuChallenge1-v0", env)
    w = new_work()
    for obs in _random_observations(20, 4):
        pol.predict(obs)
        d = float(pol.last_extras["delta_s"][0])
        assert 0.1 <= d <= 30.0
        prepare_terms(AF.arrays, obs.astype(np.float64), LOWER, UPPER, w)
        j = lu_law.cost_at_delta(w, d, pol.weights, LOWER, UPPER, 0, 1e-9)
        for fixed in (0.1, 1.0):
            j_fixed = lu_law.cost_at_delta(w, fixed, pol.weights, LOWER, UPPER, 0, 1e-9)
            assert j <= j_fixed + 1e-10 * np.log(0.1) ** 2 + 1e-12


def _climb_observations(n: int) -> list[np.ndarray]:
    """Observations along a lu2 flight of the Table 1 case +80 ft/s V0 (h and theta controlled)."""
    env = gym.make("LuClimb-v0", perturbation={"velocity_fps": 80.0})
    pol = make_controller("lu2", "LuClimb-v0", env)
    obs, _ = env.reset(seed=0)
    out = []
    for k in range(n * 100):
        action, _ = pol.predict(obs)
        obs, *_ = env.step(action)
        if k % 100 == 0:
            out.append(obs.copy())
    return out


def test_controller_ii_delta_is_the_global_minimiser() -> None:
    """The chosen Delta minimises J_k + eps ln^2(D / 1 s) over the whole interval (a 3,000-point
    log grid), not only locally."""
    env = gym.make("LuClimb-v0")
    pol = make_controller("lu2", "LuClimb-v0", env)
    w = new_work()
    grid = np.geomspace(0.1, 30.0, 3000)
    for obs in _climb_observations(25):
        pol.predict(obs)
        d = float(pol.last_extras["delta_s"][0])
        prepare_terms(AF.arrays, obs.astype(np.float64), LOWER, UPPER, w)
        best = min(_tie_broken(w, pol, g) for g in grid)
        assert _tie_broken(w, pol, d) <= best + 1e-12 + 1e-9 * abs(best)


def test_controller_ii_breaks_ties_to_the_delta_nearest_one_second() -> None:
    """With h and theta controlled by two controls J_k is zero wherever Eq. 9 is unsaturated;
    II then takes the zero-cost Delta nearest 1 s (in ratio), whatever rounding favours: none
    nearer, and J_k there no more than the tie-break term allows."""
    env = gym.make("LuClimb-v0")
    pol = make_controller("lu2", "LuClimb-v0", env)
    w = new_work()
    grid = np.geomspace(0.1, 30.0, 600)
    flat_seen = 0
    for obs in _climb_observations(25):
        pol.predict(obs)
        d = float(pol.last_extras["delta_s"][0])
        prepare_terms(AF.arrays, obs.astype(np.float64), LOWER, UPPER, w)
        j = np.array([lu_law.cost_at_delta(w, g, pol.weights, LOWER, UPPER, 0, 1e-9) for g in grid])
        zero = j <= 1e-14
        if zero.sum() < 3:
            continue
        flat_seen += 1
        nearest = grid[zero][np.argmin(np.abs(np.log(grid[zero])))]
        assert abs(np.log(d)) <= abs(np.log(nearest)) + np.log(grid[1] / grid[0])
        j_d = lu_law.cost_at_delta(w, d, pol.weights, LOWER, UPPER, 0, 1e-9)
        assert j_d <= 1e-14 + 1e-10 * np.log(nearest) ** 2
        # rounding-level perturbations of the state do not move the choice
        nudged = obs.copy()
        nudged[4] = np.nextafter(nudged[4], np.float32(np.inf))
        pol.predict(nudged)
        assert abs(float(pol.last_extras["delta_s"][0]) - d) <= 2e-3 * max(d, 1.0)
    assert flat_seen >= 5


def test_singular_effectiveness_never_nan() -> None:
    """No control effectiveness at all (no weighted row sensitive to u): hold the control."""
    env = gym.make("LuChallenge1-v0")
    pol = make_controller("lu3", "LuChallenge1-v0", env, controlled=("d",))  # d is masked out
    obs, _ = env.reset(seed=0)
    action, _ = pol.predict(obs)
    assert np.all(np.isfinite(action))
    np.testing.assert_allclose(action, obs[36:38], atol=1e-6)
    bad = obs.copy()
    bad[0] = np.nan
    assert np.all(np.isfinite(pol.predict(bad)[0]))
