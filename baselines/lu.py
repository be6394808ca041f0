"""Lu's nonlinear predictive controllers I, II, III (and a box-QP variant) as SB3-style policies.

The paper's controllers (Secs. II and IV) minimise the tracking error predicted one horizon
``Delta`` ahead, in closed form:

* **I** (``lu1``): Eq. 14 / Eq. 9 with Eqs. 10-13, ``Delta = 0.1 s``;
* **II** (``lu2``): the same law, ``Delta`` chosen at every control step in ``[0.1, 30] s`` as the
  global minimiser of ``J_k`` (Eq. 6) with the saturated Eq. 9 control (log grid, then Brent's
  bounded method), ties of a flat ``J_k`` going to the ``Delta`` nearest 1 s (see
  ``baselines.lu_law``); optional first-order smoothing of ``Delta``; the ``Delta`` used is
  exposed as ``policy.last_extras["delta_s"]``;
* **III** (``lu3``): Eq. 25 with Eqs. 26-31 (derivative feedback), ``Delta = 1.0 s``;
* **III-QP** (``lu3-qp``, beyond the paper): the exact minimiser of III's quadratic J over the
  control box instead of limiting each control.

Partition (Eq. 22): ``x1 = (theta, h, d)``, ``x2 = (V, alpha, q)``, ``u = (delta_H, delta_T)``. How
B(x) and the control-affine form are obtained from the piecewise-multilinear tables is documented
in ``baselines.lu_model``; the quadratic, its regularisation and the saturation in
``baselines.lu_law``. The controllers use the *nominal* model only (the shipped tables, no
wind, aerodynamic scale 1) and read nothing but the observation: state, reference and its
derivatives, mask, previous action (= the control now applied) and time.

**Weights.** The controlled variables are chosen by the weights (Sec. IV.A): each controlled
variable ``i`` gets ``Q_ii = w_i / sigma_i^2`` with a dimensionless weight ``w_i`` (default 1) and a
typical scale ``sigma_i`` (``TYPICAL_SCALES``), so units do not matter. Controller III's derivative
weights (``Q2`` of Eq. 24, on ``e1_dot``) are ``w_i (T_d / sigma_i)^2`` for the controlled x1
variables, ``T_d`` the derivative time (default 1 s). Only variables whose reference is defined
(observation mask) ever count. Defaults follow the paper: h and theta on the climb (Table 1),
h, V and theta on the Eq. 37 tasks (Sec. VI).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from baselines import lu_law
from baselines.policy import BasePolicy
from lucontrol_env.model.airframe import Airframe, load_airframe
from lucontrol_env.model.state import N_STATE
from lucontrol_env.sim.action import ActionMap
from lucontrol_env.sim.observation import OBS_DIM, OBS_SLICES, as_observation_batch
from lucontrol_env.tasks.catalog import (
    CLIMB_CONTROLLED,
    CLIMB_ID,
    ENV_IDS,
    challenge_env_id,
    task_spec,
)
from lucontrol_env.tasks.climb_data import load_climb_reference

_DEG = np.pi / 180.0
#: Typical scale of each variable's error (internal units) that normalises its weight.
TYPICAL_SCALES: dict[str, float] = {
    "V": 10.0,  # ft/s
    "alpha": 1.0 * _DEG,  # rad
    "theta": 1.0 * _DEG,  # rad
    "q": 1.0 * _DEG,  # rad/s
    "h": 10.0,  # ft
    "d": 100.0,  # ft
}
_X1_NAMES = ("theta", "h", "d")
_X2_NAMES = ("V", "alpha", "q")


def default_controlled(env_id: str | None) -> tuple[str, ...]:
    """The paper's controlled variables for an env (its task's ``controlled`` in the catalog: h, V,
    theta on the Eq. 37 tasks, h, theta on the climb); the climb's for an unknown id or ``None``."""
    if env_id is None:
        return CLIMB_CONTROLLED
    try:
        return task_spec(env_id).controlled
    except ValueError:
        return CLIMB_CONTROLLED


def weight_matrix(
    law: int,
    controlled: Sequence[str],
    weights: Mapping[str, float] | None = None,
    derivative_time_s: float = 1.0,
) -> np.ndarray:
    """The (3, 3) diagonals ``(Q1, Q2, Q3)`` the kernels take.

    Rows for laws I and II: Q1 on ``e1 = (theta, h, d)``, Q2 on ``e2 = (V, alpha, q)`` (Eq. 6; the
    kernel multiplies it by Delta^2). For law III: Q1 on e1, Q2 on ``e1_dot``, Q3 on e2 (Eq. 24).

    Args:
        law: ``lu_law.LAW_I``, ``LAW_II`` or ``LAW_III``.
        controlled: Names among ``V, alpha, theta, q, h, d``.
        weights: Optional dimensionless weight per name (default 1).
        derivative_time_s: Controller III's derivative time T_d (s).

    Raises:
        ValueError: On an unknown name or a negative weight.
    """
    unknown = sorted(set(controlled) - set(TYPICAL_SCALES))
    if unknown:
        raise ValueError(f"unknown controlled variables {unknown}; allowed: {list(TYPICAL_SCALES)}")
    weights = dict(weights or {})
    bad = sorted(set(weights) - set(controlled))
    if bad:
        raise ValueError(f"weights given for variables that are not controlled: {bad}")
    q = np.zeros((3, 3))
    for name in controlled:
        wi = float(weights.get(name, 1.0))
        if not np.isfinite(wi) or wi < 0.0:
            raise ValueError(f"weight of {name} must be finite and >= 0; got {wi!r}")
        qi = wi / TYPICAL_SCALES[name] ** 2
        if name in _X1_NAMES:
            k = _X1_NAMES.index(name)
            q[0, k] = qi
            if law == lu_law.LAW_III:
                q[1, k] = qi * derivative_time_s**2
        else:
            k = _X2_NAMES.index(name)
            q[2 if law == lu_law.LAW_III else 1, k] = qi
    return q


class LuController(BasePolicy):
    """One of Lu's controllers as a policy with Stable-Baselines3's ``predict``.

    Args:
        law: ``"I"``, ``"II"`` or ``"III"``.
        delta_s: Horizon Delta (s) of laws I and III.
        controlled: Controlled variables (names ``V, alpha, theta, q, h, d``).
        weights: Dimensionless weight per controlled variable (default 1 each).
        saturation: ``"clip"`` (the paper: limit each control) or ``"qp"`` (exact box minimiser).
        derivative_time_s: Law III's derivative time T_d (s).
        delta_bounds_s: Law II's search interval for Delta (s).
        delta_filter_s: Law II's first-order smoothing time constant on Delta (s); 0 for none.
        delta_xtol_s: Law II's Brent tolerance on Delta (s).
        delta_tie_weight: Law II's tie-break weight eps: it minimises ``J_k(D) + eps ln^2(D / 1 s)``.
        airframe: Nominal model tables (default the shipped ones).
    """

    name = "lu"

    def __init__(
        self,
        law: str = "III",
        *,
        delta_s: float = 1.0,
        controlled: Sequence[str] = CLIMB_CONTROLLED,
        weights: Mapping[str, float] | None = None,
        saturation: str = "clip",
        derivative_time_s: float = 1.0,
        delta_bounds_s: tuple[float, float] = (0.1, 30.0),
        delta_filter_s: float = 0.0,
        delta_xtol_s: float = 1e-3,
        delta_tie_weight: float = 1e-10,
        airframe: Airframe | None = None,
    ) -> None:
        laws = {"I": lu_law.LAW_I, "II": lu_law.LAW_II, "III": lu_law.LAW_III}
        if law not in laws:
            raise ValueError(f"law must be one of {list(laws)}; got {law!r}")
        sats = {"clip": lu_law.SAT_CLIP, "qp": lu_law.SAT_QP}
        if saturation not in sats:
            raise ValueError(f"saturation must be 'clip' or 'qp'; got {saturation!r}")
        lo, hi = (float(v) for v in delta_bounds_s)
        if not (0.0 < lo < hi and np.isfinite(hi)):
            raise ValueError(f"delta_bounds_s must satisfy 0 < low < high; got {delta_bounds_s}")
        if not (np.isfinite(delta_s) and delta_s > 0.0):
            raise ValueError(f"delta_s must be positive; got {delta_s!r}")
        if not (np.isfinite(delta_filter_s) and delta_filter_s >= 0.0):
            raise ValueError(f"delta_filter_s must be >= 0; got {delta_filter_s!r}")
        if not (np.isfinite(delta_tie_weight) and delta_tie_weight >= 0.0):
            raise ValueError(f"delta_tie_weight must be >= 0; got {delta_tie_weight!r}")
        if not (np.isfinite(derivative_time_s) and derivative_time_s >= 0.0):
            raise ValueError(f"derivative_time_s must be >= 0; got {derivative_time_s!r}")
        self.law = law
        self.controlled = tuple(controlled)
        self.saturation = saturation
        self.airframe = airframe or load_airframe()
        self._m = self.airframe.arrays
        self.action_map = ActionMap.of(self.airframe)
        self._lower, self._upper = self.action_map.lower, self.action_map.upper
        self.weights = weight_matrix(laws[law], self.controlled, weights, derivative_time_s)
        p = np.zeros(lu_law.N_PARAMS)
        p[lu_law.P_LAW] = laws[law]
        p[lu_law.P_DELTA] = delta_s
        p[lu_law.P_DMIN], p[lu_law.P_DMAX] = lo, hi
        p[lu_law.P_SAT] = sats[saturation]
        p[lu_law.P_TAU] = delta_filter_s
        p[lu_law.P_XTOL] = delta_xtol_s
        p[lu_law.P_REG] = 1e-9
        p[lu_law.P_TIE] = delta_tie_weight
        self.params = p
        self._delta_filter = np.zeros(0)
        self._time_prev = np.zeros(0)
        self.last_extras: dict[str, np.ndarray] = {}

    @property
    def delta_s(self) -> float:
        """The fixed horizon (laws I and III; law II's starting value)."""
        return float(self.params[lu_law.P_DELTA])

    def compile_kernels(self) -> None:
        """Compile the law's kernel for one observation (what a single env's flight calls), on
        throw-away arrays: the policy's own state is untouched."""
        obs, _ = as_observation_batch(np.zeros(OBS_DIM), self.observation_dtype)
        lu_law.control_batch(
            self._m, obs, self._lower, self._upper, self.params, self.weights,
            np.full(1, self.delta_s), np.full(1, -np.inf), np.zeros(1, dtype=np.bool_),
            np.empty((1, 2), dtype=np.float32), np.empty(1),
        )  # fmt: skip

    def _predict_batch(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        """Actions in [-1, 1]^2 (float32) of the batch; ``self.last_extras["delta_s"]`` holds the
        Delta used per row."""
        obs = np.ascontiguousarray(obs)
        n = obs.shape[0]
        if self._delta_filter.shape[0] != n:
            self._delta_filter = np.full(n, self.delta_s)
            self._time_prev = np.full(n, -np.inf)
        action = np.empty((n, 2), dtype=np.float32)
        delta = np.empty(n)
        lu_law.control_batch(
            self._m, obs, self._lower, self._upper, self.params, self.weights,
            self._delta_filter, self._time_prev, episode_start, action, delta,
        )  # fmt: skip
        self.last_extras = {"delta_s": delta}
        return action

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(law={self.law!r}, delta_s={self.delta_s:g}, "
            f"controlled={self.controlled}, saturation={self.saturation!r})"
        )


class LuControllerI(LuController):
    """Controller I: Eq. 14, Delta = 0.1 s (Table 1)."""

    name = "lu1"

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("delta_s", 0.1)
        super().__init__("I", **kwargs)


class LuControllerII(LuController):
    """Controller II: Eq. 14 with Delta in [0.1, 30] s re-optimised at every step (Table 1)."""

    name = "lu2"

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("delta_s", 1.0)
        super().__init__("II", **kwargs)


class LuControllerIII(LuController):
    """Controller III: Eq. 25 with derivative feedback, Delta = 1.0 s (Table 2, Sec. V, VI)."""

    name = "lu3"

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("delta_s", 1.0)
        super().__init__("III", **kwargs)


class LuControllerIIIQP(LuControllerIII):
    """Controller III with the exact box-constrained minimiser of its J instead of limiting."""

    name = "lu3-qp"

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("saturation", "qp")
        super().__init__(**kwargs)


CONTROLLERS: dict[str, type[LuController]] = {
    "lu1": LuControllerI,
    "lu2": LuControllerII,
    "lu3": LuControllerIII,
    "lu3-qp": LuControllerIIIQP,
}


def _env_airframe(env: Any) -> Airframe | None:
    base = getattr(env, "unwrapped", None)
    airframe = getattr(base, "airframe", None)
    return airframe if isinstance(airframe, Airframe) else None


def make_controller(name: str, env_id: str | None = None, env: Any = None, **kwargs: Any):
    """Build a registered Lu controller with the paper's controlled variables for ``env_id``.

    Args:
        name: ``lu1``, ``lu2``, ``lu3`` or ``lu3-qp``.
        env_id: The env it will fly (chooses the controlled variables).
        env: The env instance, if any (its nominal tables are used).
        **kwargs: Overrides of ``LuController``'s arguments.
    """
    if name not in CONTROLLERS:
        raise ValueError(f"unknown Lu controller {name!r}; allowed: {sorted(CONTROLLERS)}")
    kwargs.setdefault("controlled", default_controlled(env_id))
    if "airframe" not in kwargs:
        kwargs["airframe"] = _env_airframe(env)
    return CONTROLLERS[name](**kwargs)


def sample_observations(env: Any, n: int, seed: int = 0, steps: int = 200) -> np.ndarray:
    """Realistic observations for timing: one flight of ``env`` under lu3, rows repeated with
    small noise on the state to ``n`` rows."""
    policy = make_controller("lu3", getattr(getattr(env, "spec", None), "id", None), env)
    obs, _ = env.reset(seed=seed)
    rows = [obs]
    for _ in range(steps):
        action, _ = policy.predict(obs)
        obs, _, term, trunc, _ = env.step(action)
        rows.append(obs)
        if term or trunc:
            obs, _ = env.reset()
    base = np.asarray(rows, dtype=np.float32)
    rng = np.random.default_rng(seed)
    out = base[rng.integers(0, base.shape[0], size=n)].copy()
    out[:, OBS_SLICES["state"]] *= 1.0 + 1e-3 * rng.standard_normal((n, N_STATE)).astype(np.float32)
    return out


def benchmark_control_rate(
    name: str, n_envs: int = 1, seconds: float = 1.0, env_id: str | None = None
) -> float:
    """Control evaluations per second of a Lu controller, one ``predict`` call per batch.

    Args:
        name: ``lu1``, ``lu2``, ``lu3`` or ``lu3-qp``.
        n_envs: Batch size N (1 = single observation of shape (40,)).
        seconds: Timing budget (s) after a warm-up.
        env_id: Env that supplies the observations (default LuClimb-v0, else LuChallenge1-v0).

    Returns:
        Evaluations per second (batch size times calls per second).
    """
    if env_id is None:
        try:
            load_climb_reference()
            env_id = CLIMB_ID
        except Exception:
            env_id = challenge_env_id(1)
    if env_id not in ENV_IDS:
        raise ValueError(f"unknown env {env_id!r}; allowed: {', '.join(ENV_IDS)}")
    env = gym.make(env_id)
    policy = make_controller(name, env_id, env)
    obs = sample_observations(env, max(int(n_envs), 1))
    batch = obs[0] if n_envs == 1 else obs
    for _ in range(3):
        policy.predict(batch)
    calls, start = 0, time.perf_counter()
    while True:
        for _ in range(10):
            policy.predict(batch)
        calls += 10
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return calls * max(int(n_envs), 1) / elapsed
