"""The NMPC step as a QP with an exact penalty on the state constraints, solved by ``qpsolvers``.

One Gauss-Newton step of the NMPC (``baselines.nmpc``) is the bounded least-squares problem
``min 1/2 ||J dv + r||^2, lo <= dv <= hi`` in the scaled control increments ``dv``. With the
linearised state constraints ``A dv <= b`` (``baselines.nmpc_constraints``), the rows the
linearisation point already violates (``b_r < 0``) are softened by a slack each, ``s_r >= 0``, and
the others are kept hard (elastic mode):

    minimise    1/2 dv^T (J^T J) dv + (J^T r)^T dv + rho sum_r s_r + 1/2 mu sum_r s_r^2
    subject to  A dv - E s <= b,   lo <= dv <= hi,   s >= 0,

with ``E`` selecting the softened rows. ``dv = 0, s_r = -b_r`` is feasible, so the problem always
has a solution; the linear term makes the penalty exact (an L1 penalty: for ``rho`` above the
multipliers every violation that can be removed is, and one that cannot, such as a ground too close
to avoid at the first node, is made as small as possible at every node separately). ``mu`` keeps
the Hessian positive definite in ``s``. Solved by a dense QP solver through ``qpsolvers`` (default
DAQP, a dual active-set method).
"""

from __future__ import annotations

import numpy as np
import qpsolvers

#: ``(rho, mu)`` of the penalty, relative to the largest diagonal entry of ``J^T J`` (at least 1).
DEFAULT_PENALTY = (1.0e3, 1.0)
DEFAULT_SOLVER = "daqp"


def solve_penalised_qp(
    jac: np.ndarray,
    res: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    penalty: tuple[float, float] = DEFAULT_PENALTY,
    solver: str = DEFAULT_SOLVER,
) -> np.ndarray | None:
    """The step ``dv`` of the penalised QP (module docstring), or ``None`` if the solver fails.

    Args:
        jac: ``J`` (M, n).
        res: ``r`` (M,).
        lo, hi: Bounds on ``dv`` (n,).
        a, b: Constraint rows (R, n) and right-hand sides (R,).
        penalty: ``(rho, mu)`` relative to the Hessian's scale.
        solver: A ``qpsolvers`` solver name.
    """
    n = jac.shape[1]
    hess = jac.T @ jac
    grad = jac.T @ res
    if a.shape[0] == 0:
        p, q, g, h = hess, grad, None, None
        lb, ub = lo, hi
    else:
        soft = np.flatnonzero(b < 0.0)
        ns = soft.size
        scale = max(1.0, float(np.max(np.diag(hess))))
        rho, mu = penalty[0] * scale, penalty[1] * scale
        p = np.zeros((n + ns, n + ns))
        p[:n, :n] = hess
        p[n:, n:] = mu * np.eye(ns)
        q = np.concatenate([grad, np.full(ns, rho)])
        g = np.zeros((a.shape[0], n + ns))
        g[:, :n] = a
        g[soft, n + np.arange(ns)] = -1.0
        h = b
        lb = np.concatenate([lo, np.zeros(ns)])
        ub = np.concatenate([hi, np.full(ns, np.inf)])
    try:
        z = qpsolvers.solve_qp(p, q, g, h, lb=lb, ub=ub, solver=solver)
    except Exception:  # noqa: BLE001 - any solver failure falls back to the bounded least squares
        return None
    if z is None or not np.all(np.isfinite(z)):
        return None
    return np.asarray(z[:n], dtype=np.float64)
