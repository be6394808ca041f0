"""Lu's control laws I, II, III and the box-QP variant, as compiled kernels over a batch.

Both performance indices of the paper are sums of weighted squares of residuals that are affine in
the control increment ``du = u - u_prev`` (see ``baselines.lu_model`` for the model terms):

    J(du) = 1/2 sum_i Q_i (R_i + M_i du)^2 ,     i = 1..9 (three blocks of three rows).

*Eq. 6 form (controllers I and II)*, from the Taylor predictions Eqs. 4, 5, 7, 8:

    block 1: R = P1 = e1 + D e1_dot + D^2/2 P,  M = D^2/2 G,  Q = Q1          (e1 at t + D)
    block 3: R = P2 = e2 + D (f2 - s2_dot),     M = D B,      Q = D^2 Q2       (e2 at t + D)

*Eq. 24 form (controller III)*, with the derivative-error term:

    block 1: as above, Q = Q1;   block 2: R = e1_dot + D P, M = D G, Q = Q2    (e1_dot at t + D)
    block 3: R = e2 + D (f2 - s2_dot), M = D B, Q = Q3

where ``P = F11 f1 + F12 f2 - s1_ddot``, ``G = F12 B`` and D is Delta. Setting dJ/du = 0 gives
``(sum Q_i M_i M_i^T) du = -sum Q_i M_i R_i``, which is Eq. 9 (with Eqs. 10-13) multiplied by D^4
for the Eq. 6 form and exactly Eq. 25 (with Eqs. 26-31) for the Eq. 24 form: the same control.

*Regularisation.* The 2x2 system is solved in controls normalised by their ranges,
``z = du / (upper - lower)``, with ``W_n + lam I``, ``lam = 1e-9 trace(W_n)``. If ``trace(W_n)`` is
zero (no control effectiveness at all, e.g. every weighted row insensitive to both controls) then
``c`` is zero too and the law holds the current control (``du = 0``). A near-singular direction
(one control ineffective, or fewer independent controlled rows than controls) thus gets a
minimum-norm-like, bounded increment, never NaN. A non-finite or unflyable observation also holds
the current control.

*Saturation.* ``clip``: the paper's limiter, each control clipped to its limit. ``qp``: the exact
minimiser of the same quadratic over the control box (strictly convex after regularisation): the
unconstrained optimum if inside, else the best of the four edges' 1-D minimisers (corners
included by clipping on each edge).

*Controller II.* D at each step minimises ``J_k(D) = J(D, du_sat(D))`` (Eq. 6 with the Eq. 9
control as applied, i.e. saturated) over ``[D_min, D_max]``. ``J_k`` is often flat: when the
controlled variables are as many as the controls and Q2 = 0 (the paper's Table 1 choice, h and
theta) the unsaturated Eq. 9 control zeroes the predicted errors, so ``J_k(D) = 0`` (to rounding) for
every D at which it stays inside the limits, and a plain minimiser returns whichever of those D
rounding favours (so D, the gain 1/D and the flight change with the sampling instants). The paper
does not say how such ties are broken; here they go to the D nearest 1 s (in ratio; the horizon of
controller III, the paper's "modest gain") by minimising ``J_k(D) + eps ln^2(D / 1 s)``,
``eps = 1e-10`` (at most 3e-9, the J of a 0.0008 ft altitude error: far above rounding, far below
any error that matters). The minimum is global: the cost is sampled at 16
log-spaced D (and at 1 s), and Brent's bounded method (the algorithm of
``scipy.optimize.fminbound``) refines the best sample between its neighbours, so the chosen D is a
function of the state and never worse than any sample. An optional first-order filter
``D_f += (D* - D_f)(1 - exp(-dt / tau))`` smooths D (the paper's remark); the control then uses D_f.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from baselines.lu_model import (
    N_WORK_ROWS,
    W_B0,
    W_B1,
    W_E1,
    W_E1D,
    W_E2,
    W_G0,
    W_G1,
    W_M0,
    W_M1,
    W_MASK,
    W_P,
    W_Q,
    W_R,
    W_R2,
    W_U,
    prepare_terms,
)
from lucontrol_env.model.airframe import ModelArrays
from lucontrol_env.sim.observation import OBS_TIME, TIME_SCALE_S

LAW_I, LAW_II, LAW_III = 0, 1, 2
SAT_CLIP, SAT_QP = 0, 1
#: Layout of the parameter vector of the kernels.
P_LAW, P_DELTA, P_DMIN, P_DMAX, P_SAT, P_TAU, P_XTOL, P_REG, P_TIE = range(9)
N_PARAMS = 9
#: Log-spaced horizons at which controller II samples its cost before Brent's refinement.
DELTA_GRID_POINTS = 16
_X1_STATE = (2, 4, 5)
_X2_STATE = (0, 1, 3)
_CANDIDATE_DELTA_S = 1.0
_PARALLEL_MIN_BATCH = 64
_GOLDEN = 0.5 * (3.0 - np.sqrt(5.0))
_SQRT_EPS = np.sqrt(2.2e-16)


@njit(cache=True, inline="always")
def build_quadratic(form: int, delta_s: float, w: np.ndarray, weights: np.ndarray) -> None:
    """Fill the residual rows ``R, M0, M1, Q`` of ``w`` for the Eq. 6 (form 0) or Eq. 24 (form 1)
    index at horizon ``delta_s``; ``weights`` (3, 3) are Q1, Q2, Q3 diagonals, masked here."""
    d2 = 0.5 * delta_s * delta_s
    mask = w[W_MASK]
    for i in range(3):
        m1 = mask[_X1_STATE[i]]
        m2 = mask[_X2_STATE[i]]
        w[W_R, i] = w[W_E1, i] + delta_s * w[W_E1D, i] + d2 * w[W_P, i]
        w[W_M0, i] = d2 * w[W_G0, i]
        w[W_M1, i] = d2 * w[W_G1, i]
        w[W_Q, i] = weights[0, i] * m1
        if form == 1:
            w[W_R, 3 + i] = w[W_E1D, i] + delta_s * w[W_P, i]
            w[W_M0, 3 + i] = delta_s * w[W_G0, i]
            w[W_M1, 3 + i] = delta_s * w[W_G1, i]
            w[W_Q, 3 + i] = weights[1, i] * m1
            q3 = weights[2, i] * m2
        else:
            w[W_R, 3 + i] = 0.0
            w[W_M0, 3 + i] = 0.0
            w[W_M1, 3 + i] = 0.0
            w[W_Q, 3 + i] = 0.0
            q3 = delta_s * delta_s * weights[1, i] * m2
        w[W_R, 6 + i] = w[W_E2, i] + delta_s * w[W_R2, i]
        w[W_M0, 6 + i] = delta_s * w[W_B0, i]
        w[W_M1, 6 + i] = delta_s * w[W_B1, i]
        w[W_Q, 6 + i] = q3


@njit(cache=True, inline="always")
def quadratic_cost(w: np.ndarray, du0: float, du1: float) -> float:
    """``J(du) = 1/2 sum Q_i (R_i + M_i du)^2`` of the rows in ``w``."""
    j = 0.0
    for i in range(9):
        r = w[W_R, i] + w[W_M0, i] * du0 + w[W_M1, i] * du1
        j += w[W_Q, i] * r * r
    return 0.5 * j


@njit(cache=True, inline="always")
def _normal_equations(
    w: np.ndarray, r0: float, r1: float, reg_rel: float
) -> tuple[float, float, float, float, float, bool]:
    """Normalised ``W_n + lam I`` entries and ``c_n`` (controls scaled by ranges r0, r1)."""
    a00 = a01 = a11 = c0 = c1 = 0.0
    for i in range(9):
        q = w[W_Q, i]
        if q == 0.0:
            continue
        m0, m1 = w[W_M0, i] * r0, w[W_M1, i] * r1
        a00 += q * m0 * m0
        a01 += q * m0 * m1
        a11 += q * m1 * m1
        c0 += q * m0 * w[W_R, i]
        c1 += q * m1 * w[W_R, i]
    tr = a00 + a11
    if not (tr > 0.0) or not np.isfinite(tr):
        return 0.0, 0.0, 0.0, 0.0, 0.0, False
    lam = reg_rel * tr
    return a00 + lam, a01, a11 + lam, c0, c1, True


@njit(cache=True, inline="always")
def _qp_value(a00, a01, a11, c0, c1, z0, z1) -> float:
    return 0.5 * (a00 * z0 * z0 + 2.0 * a01 * z0 * z1 + a11 * z1 * z1) + c0 * z0 + c1 * z1


@njit(cache=True, inline="always")
def solve_box_qp(
    a00: float, a01: float, a11: float, c0: float, c1: float,
    lo0: float, hi0: float, lo1: float, hi1: float,
) -> tuple[float, float]:  # fmt: skip
    """Exact minimiser of ``1/2 z^T A z + c^T z`` over the box, A symmetric positive definite."""
    det = a00 * a11 - a01 * a01
    z0 = (-c0 * a11 + c1 * a01) / det
    z1 = (-c1 * a00 + c0 * a01) / det
    if lo0 <= z0 <= hi0 and lo1 <= z1 <= hi1:
        return z0, z1
    best0, best1, best = 0.0, 0.0, np.inf
    for edge in range(4):
        if edge < 2:  # z0 fixed at a bound, minimise over z1
            f0 = lo0 if edge == 0 else hi0
            f1 = min(max(-(c1 + a01 * f0) / a11, lo1), hi1)
        else:  # z1 fixed
            f1 = lo1 if edge == 2 else hi1
            f0 = min(max(-(c0 + a01 * f1) / a00, lo0), hi0)
        v = _qp_value(a00, a01, a11, c0, c1, f0, f1)
        if v < best:
            best, best0, best1 = v, f0, f1
    return best0, best1


@njit(cache=True)
def solve_increment(
    w: np.ndarray, lower: np.ndarray, upper: np.ndarray, saturation: int, reg_rel: float
) -> tuple[float, float, float, float]:
    """Control increment of the rows in ``w``: ``(du0, du1)`` applied (saturated) and the
    unsaturated closed-form ``(du0, du1)``. The controls are scaled by their ranges (the action
    map's limits ``lower``, ``upper``)."""
    r0, r1 = upper[0] - lower[0], upper[1] - lower[1]
    a00, a01, a11, c0, c1, ok = _normal_equations(w, r0, r1, reg_rel)
    u0, u1 = w[W_U, 0], w[W_U, 1]
    if not ok:
        return 0.0, 0.0, 0.0, 0.0
    det = a00 * a11 - a01 * a01
    z0 = (-c0 * a11 + c1 * a01) / det
    z1 = (-c1 * a00 + c0 * a01) / det
    free0, free1 = z0 * r0, z1 * r1
    if saturation == SAT_QP:
        lo0, hi0 = (lower[0] - u0) / r0, (upper[0] - u0) / r0
        lo1, hi1 = (lower[1] - u1) / r1, (upper[1] - u1) / r1
        q0, q1 = solve_box_qp(a00, a01, a11, c0, c1, lo0, hi0, lo1, hi1)
        return q0 * r0, q1 * r1, free0, free1
    d0 = min(max(u0 + free0, lower[0]), upper[0]) - u0
    d1 = min(max(u1 + free1, lower[1]), upper[1]) - u1
    return d0, d1, free0, free1


@njit(cache=True)
def cost_at_delta(
    w: np.ndarray, delta_s: float, weights: np.ndarray, lower: np.ndarray, upper: np.ndarray,
    saturation: int, reg_rel: float,
) -> float:  # fmt: skip
    """Controller II's ``J_k(D)``: Eq. 6 at horizon D with the Eq. 9 control as applied."""
    build_quadratic(0, delta_s, w, weights)
    d0, d1, _, _ = solve_increment(w, lower, upper, saturation, reg_rel)
    return quadratic_cost(w, d0, d1)


@njit(cache=True)
def tie_broken_cost(
    w: np.ndarray, delta_s: float, weights: np.ndarray, lower: np.ndarray, upper: np.ndarray,
    saturation: int, reg_rel: float, tie_weight: float,
) -> float:  # fmt: skip
    """What controller II minimises: ``J_k(D) + eps ln^2(D / 1 s)`` (``eps = tie_weight``), see the
    module."""
    lg = np.log(delta_s / _CANDIDATE_DELTA_S)
    return (
        cost_at_delta(w, delta_s, weights, lower, upper, saturation, reg_rel) + tie_weight * lg * lg
    )


@njit(cache=True)
def _brent_bounded(
    w: np.ndarray, weights: np.ndarray, lower: np.ndarray, upper: np.ndarray, saturation: int,
    reg_rel: float, tie_weight: float, a: float, b: float, xatol: float,
) -> tuple[float, float]:  # fmt: skip
    """Brent's bounded minimisation of ``tie_broken_cost`` on ``[a, b]`` (the algorithm of
    ``scipy.optimize.fminbound``). Returns ``(D, cost)``."""
    lo, hi = a, b
    fulc = lo + _GOLDEN * (hi - lo)
    nfc, xf = fulc, fulc
    rat = e = 0.0
    fx = tie_broken_cost(w, xf, weights, lower, upper, saturation, reg_rel, tie_weight)
    ffulc = fnfc = fx
    xm = 0.5 * (lo + hi)
    tol1 = _SQRT_EPS * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    n_eval = 1
    while abs(xf - xm) > (tol2 - 0.5 * (hi - lo)) and n_eval < 200:
        golden = True
        if abs(e) > tol1:
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = rat
            if abs(p) < abs(0.5 * q * r) and p > q * (lo - xf) and p < q * (hi - xf):
                rat = p / q
                x = xf + rat
                if (x - lo) < tol2 or (hi - x) < tol2:
                    rat = tol1 if xm >= xf else -tol1
            else:
                golden = True
        if golden:
            e = (lo - xf) if xf >= xm else (hi - xf)
            rat = _GOLDEN * e
        step = max(abs(rat), tol1)
        x = xf + step if rat >= 0.0 else xf - step
        fu = tie_broken_cost(w, x, weights, lower, upper, saturation, reg_rel, tie_weight)
        n_eval += 1
        if fu <= fx:
            if x >= xf:
                lo = xf
            else:
                hi = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                lo = x
            else:
                hi = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (lo + hi)
        tol1 = _SQRT_EPS * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
    return xf, fx


@njit(cache=True)
def optimal_delta(
    w: np.ndarray, weights: np.ndarray, lower: np.ndarray, upper: np.ndarray, saturation: int,
    reg_rel: float, a: float, b: float, xatol: float, tie_weight: float,
) -> tuple[float, float]:  # fmt: skip
    """Controller II's horizon: the global minimiser of ``tie_broken_cost`` on ``[a, b]``.

    The cost is first sampled at ``DELTA_GRID_POINTS`` log-spaced horizons (and at 1 s); Brent's
    bounded method then refines the best sample within its two neighbours. Returns ``(D, J_k(D))``
    (``J_k`` without the tie-break term)."""
    n = DELTA_GRID_POINTS
    ratio = (b / a) ** (1.0 / (n - 1))
    best_i, best_d, best_c = 0, a, np.inf
    g = a
    for i in range(n):
        g = b if i == n - 1 else g
        c = tie_broken_cost(w, g, weights, lower, upper, saturation, reg_rel, tie_weight)
        if c < best_c:
            best_i, best_d, best_c = i, g, c
        g *= ratio
    lo = a * ratio ** max(best_i - 1, 0)
    hi = b if best_i >= n - 2 else a * ratio ** (best_i + 1)
    d_b, c_b = _brent_bounded(w, weights, lower, upper, saturation, reg_rel, tie_weight,
                              lo, hi, xatol)  # fmt: skip
    if c_b < best_c:
        best_d, best_c = d_b, c_b
    if a <= _CANDIDATE_DELTA_S <= b:
        c = tie_broken_cost(w, _CANDIDATE_DELTA_S, weights, lower, upper, saturation, reg_rel,
                            tie_weight)  # fmt: skip
        if c < best_c:
            best_d, best_c = _CANDIDATE_DELTA_S, c
    return best_d, best_c - tie_weight * np.log(best_d / _CANDIDATE_DELTA_S) ** 2


@njit(cache=True, inline="always")
def _apply_increment(
    w: np.ndarray, lower: np.ndarray, upper: np.ndarray, params: np.ndarray, weights: np.ndarray,
    ok: bool, delta: float, i: int, out_action: np.ndarray, out_delta: np.ndarray,
) -> None:  # fmt: skip
    """The control at horizon ``delta`` (the current control if ``ok`` is false) into
    ``out_action[i]`` ([-1, 1]^2, float32) and ``delta`` into ``out_delta[i]``."""
    d0 = d1 = 0.0
    if ok:
        form = 1 if int(params[P_LAW]) == LAW_III else 0
        build_quadratic(form, delta, w, weights)
        d0, d1, _, _ = solve_increment(w, lower, upper, int(params[P_SAT]), params[P_REG])
    for j in range(2):
        u = w[W_U, j] + (d0 if j == 0 else d1)
        # ActionMap.to_action, compiled here: mapping outside the kernel would cost each
        # single-observation call about as much again as the law itself.
        a = 2.0 * (u - lower[j]) / (upper[j] - lower[j]) - 1.0
        out_action[i, j] = min(max(a, -1.0), 1.0)
    out_delta[i] = delta


@njit(cache=True)
def control_one(
    m: ModelArrays, obs: np.ndarray, lower: np.ndarray, upper: np.ndarray, params: np.ndarray,
    weights: np.ndarray, w: np.ndarray, i: int, out_action: np.ndarray, out_delta: np.ndarray,
) -> None:  # fmt: skip
    """Controllers I and III (the fixed horizon ``params[P_DELTA]``): the control of observation
    ``obs`` (row ``i`` of the batch) into ``out_action[i]`` ([-1, 1]^2, float32) and the horizon
    into ``out_delta[i]``."""
    ok = prepare_terms(m, obs, lower, upper, w)
    _apply_increment(
        w, lower, upper, params, weights, ok, params[P_DELTA], i, out_action, out_delta
    )


@njit(cache=True)
def control_one_searched(
    m: ModelArrays, obs: np.ndarray, lower: np.ndarray, upper: np.ndarray, params: np.ndarray,
    weights: np.ndarray, w: np.ndarray, delta_filter: np.ndarray, time_prev: np.ndarray,
    start: bool, i: int, out_action: np.ndarray, out_delta: np.ndarray,
) -> None:  # fmt: skip
    """Controller II: as ``control_one`` at the horizon ``optimal_delta`` finds (filtered
    with time constant ``params[P_TAU]`` over the row's ``delta_filter``, ``time_prev``)."""
    ok = prepare_terms(m, obs, lower, upper, w)
    delta = params[P_DELTA]
    if ok:
        d_star, _ = optimal_delta(
            w, weights, lower, upper, int(params[P_SAT]), params[P_REG], params[P_DMIN],
            params[P_DMAX], params[P_XTOL], params[P_TIE],
        )  # fmt: skip
        t_now = obs[OBS_TIME] * TIME_SCALE_S
        tau = params[P_TAU]
        if tau > 0.0 and not start and t_now > time_prev[i]:
            alpha = 1.0 - np.exp(-(t_now - time_prev[i]) / tau)
            delta = delta_filter[i] + alpha * (d_star - delta_filter[i])
        else:
            delta = d_star
        delta_filter[i] = delta
        time_prev[i] = t_now
    _apply_increment(w, lower, upper, params, weights, ok, delta, i, out_action, out_delta)


# The batch kernels, one pair (serial, parallel) per horizon rule, so that a law compiles only its
# own: controllers I and III never compile controller II's horizon search.


@njit(cache=True, inline="always")
def _fixed_range(m, obs, lower, upper, params, weights, lo, hi, out_action, out_delta):  # fmt: skip
    w = np.zeros((N_WORK_ROWS, 9))
    for i in range(lo, hi):
        control_one(m, obs[i], lower, upper, params, weights, w, i, out_action, out_delta)


@njit(cache=True, inline="always")
def _searched_range(m, obs, lower, upper, params, weights, delta_filter, time_prev, starts,
                    lo, hi, out_action, out_delta):  # fmt: skip
    w = np.zeros((N_WORK_ROWS, 9))
    for i in range(lo, hi):
        control_one_searched(m, obs[i], lower, upper, params, weights, w, delta_filter,
                             time_prev, starts[i], i, out_action, out_delta)  # fmt: skip


@njit(cache=True)
def control_batch_serial(m, obs, lower, upper, params, weights, delta_filter, time_prev, starts,
                         out_action, out_delta):  # fmt: skip
    """Controls of a batch ``obs`` (N, 40) in one thread; see ``control_one``."""
    _fixed_range(m, obs, lower, upper, params, weights, 0, obs.shape[0], out_action, out_delta)


@njit(cache=True, parallel=True)
def control_batch_parallel(m, obs, lower, upper, params, weights, delta_filter, time_prev, starts,
                           out_action, out_delta):  # fmt: skip
    """Controls of a batch ``obs`` (N, 40) over all threads (chunks with their own work arrays)."""
    n = obs.shape[0]
    n_chunks = min(n, 256)
    for c in prange(n_chunks):
        _fixed_range(m, obs, lower, upper, params, weights, c * n // n_chunks,
                     (c + 1) * n // n_chunks, out_action, out_delta)  # fmt: skip


@njit(cache=True)
def control_batch_serial_searched(m, obs, lower, upper, params, weights, delta_filter, time_prev,
                                  starts, out_action, out_delta):  # fmt: skip
    """``control_batch_serial`` for controller II (``control_one_searched``)."""
    _searched_range(m, obs, lower, upper, params, weights, delta_filter, time_prev, starts, 0,
                    obs.shape[0], out_action, out_delta)  # fmt: skip


@njit(cache=True, parallel=True)
def control_batch_parallel_searched(m, obs, lower, upper, params, weights, delta_filter,
                                    time_prev, starts, out_action, out_delta):  # fmt: skip
    """``control_batch_parallel`` for controller II (``control_one_searched``)."""
    n = obs.shape[0]
    n_chunks = min(n, 256)
    for c in prange(n_chunks):
        _searched_range(m, obs, lower, upper, params, weights, delta_filter, time_prev, starts,
                        c * n // n_chunks, (c + 1) * n // n_chunks, out_action, out_delta)  # fmt: skip


def control_batch(m, obs, lower, upper, params, weights, delta_filter, time_prev, starts,
                  out_action, out_delta) -> None:  # fmt: skip
    """The law's kernel (controller II's or the fixed-horizon one), serial for small batches and
    parallel for large."""
    parallel = obs.shape[0] >= _PARALLEL_MIN_BATCH
    if int(params[P_LAW]) == LAW_II:
        kernel = control_batch_parallel_searched if parallel else control_batch_serial_searched
    else:
        kernel = control_batch_parallel if parallel else control_batch_serial
    kernel(m, obs, lower, upper, params, weights, delta_filter, time_prev, starts, out_action,
           out_delta)  # fmt: skip
