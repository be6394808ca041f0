"""The shipped minimum-time-climb reference: building it consistent with the run-time model,
saving it with a hash manifest, and loading it.

Why a build step. The optimiser (``lucontrol_env.trajopt.climb``) works on a smooth surrogate
of the tables, so its optimal controls, replayed on the run-time (linear-interpolation) model,
would drift off its states. The paper's claim that a Lu controller tracks the reference exactly
from zero initial error needs a reference that *is* a trajectory of the run-time model. So the
stored states are the run-time model integrated (the environments' own RK4 and sub-steps)
under the stored controls, and the stored controls are the optimal controls plus a small
time-varying LQR correction that keeps the integration on the optimal path:

    u_k = clip(u_opt(t_k) - K_k (x_k - x_opt(t_k))),

with ``K_k`` from the discrete algebraic Riccati equation of the run-time model linearised (central
differences over one control step) about the optimal path every ``gain_interval_s``. Then
``s_dot = f(s, u)`` exactly, and ``s_ddot`` of the kinematic states is the closed-form derivative
of Eqs. 17, 19, 20 (``theta_ddot = q_dot``, ``h_ddot = V_dot sin(gamma) + V cos(gamma) gamma_dot``,
``d_ddot = V_dot cos(gamma) - V sin(gamma) gamma_dot``, ``gamma_dot = q - alpha_dot``); that of the
dynamic states (not used by the controllers) by central differences of ``s_dot``.

Replaying the stored controls at the stored control interval reproduces the stored states to
rounding; at other control intervals the replay holds interpolated controls and drifts slowly.
"""

from __future__ import annotations

import hashlib
import io
import json
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from lucontrol_env.io import atomic_write_files, to_jsonable
from lucontrol_env.model.airframe import (
    DATA_DIR,
    Airframe,
    TableFileError,
    load_airframe,
    read_npz_arrays,
)
from lucontrol_env.model.dynamics import state_derivative_nominal
from lucontrol_env.model.integrate import advance, substeps_for
from lucontrol_env.model.state import IALPHA, ID, IH, IQ, ITHETA, IV, N_STATE
from lucontrol_env.sim.action import ActionMap
from lucontrol_env.tasks.references import Reference

CLIMB_FILE = DATA_DIR / "climb_reference.npz"
CLIMB_MANIFEST = DATA_DIR / "climb_reference.json"
CLIMB_FORMAT_VERSION = 1
_UNUSED = np.array([0.0, 1.0])
#: LQR weights of the correction: typical state errors (V ft/s, alpha, theta rad, q rad/s, h ft)
#: and control moves (stabilator rad, throttle deg), Bryson-rule Q = diag(1/scale^2).
LQR_STATE_SCALE = (10.0, 0.02, 0.02, 0.05, 20.0)
LQR_CONTROL_SCALE = (0.1, 20.0)


def _step(m, x: np.ndarray, u: np.ndarray, dt_s: float, n_sub: int) -> np.ndarray:
    y = x.copy()
    act = u.copy()
    advance(m, y, act, u, dt_s, n_sub, 0, _UNUSED, _UNUSED, np.ones(3), 0.0, 0.0, np.empty((5, 6)))
    return y


def _lqr_gain(m, x: np.ndarray, u: np.ndarray, dt_s: float, n_sub: int) -> np.ndarray:
    """Discrete LQR gain (2 x 6, zero on down-range) of the run-time model about ``(x, u)``."""
    from scipy.linalg import solve_discrete_are

    idx = [IV, IALPHA, ITHETA, IQ, IH]
    ex = np.array([1.0, 1e-4, 1e-4, 1e-4, 1.0])
    eu = np.array([1e-4, 0.1])
    a = np.zeros((5, 5))
    b = np.zeros((5, 2))
    for j, i in enumerate(idx):
        dx = np.zeros(6)
        dx[i] = ex[j]
        a[:, j] = (_step(m, x + dx, u, dt_s, n_sub) - _step(m, x - dx, u, dt_s, n_sub))[idx] / (
            2 * ex[j]
        )
    for j in range(2):
        du = np.zeros(2)
        du[j] = eu[j]
        b[:, j] = (_step(m, x, u + du, dt_s, n_sub) - _step(m, x, u - du, dt_s, n_sub))[idx] / (
            2 * eu[j]
        )
    q = np.diag(1.0 / np.array(LQR_STATE_SCALE) ** 2)
    r = np.diag(1.0 / np.array(LQR_CONTROL_SCALE) ** 2)
    p = solve_discrete_are(a, b, q, r)
    k5 = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    k = np.zeros((2, 6))
    k[:, idx] = k5
    return k


def build_climb_reference(
    time_s: np.ndarray,
    states: np.ndarray,
    controls: np.ndarray,
    *,
    airframe: Airframe | None = None,
    dt_s: float = 0.02,
    gain_interval_s: float = 0.5,
    metadata: dict[str, Any] | None = None,
) -> Reference:
    """Fly the run-time model along an optimal path and tabulate the result as a ``Reference``.

    Args:
        time_s: Optimiser sample times (ascending), from 0 to the final time.
        states: Optimal states at ``time_s`` (n, 6).
        controls: Optimal controls at ``time_s`` (n, 2), ``(stabilator_rad, throttle_deg)``.
        airframe: Run-time model; default the shipped tables.
        dt_s: Control interval of the tabulated reference (the environments' default).
        gain_interval_s: How often the LQR correction gain is recomputed.
        metadata: Extra provenance stored with the reference.

    Returns:
        The reference, with ``control`` = the applied (stored) controls.
    """
    airframe = airframe or load_airframe()
    m = airframe.arrays
    n_sub = substeps_for(dt_s)
    t_opt = np.asarray(time_s, dtype=float)
    xs, us = np.asarray(states, dtype=float), np.asarray(controls, dtype=float)
    n_steps = int(np.floor(t_opt[-1] / dt_s + 1e-9))
    action_map = ActionMap.of(airframe)
    lower, upper = action_map.lower, action_map.upper

    def x_opt(t: float) -> np.ndarray:
        return np.array([np.interp(t, t_opt, xs[:, i]) for i in range(N_STATE)])

    def u_opt(t: float) -> np.ndarray:
        return np.array([np.interp(t, t_opt, us[:, i]) for i in range(2)])

    x = x_opt(0.0)
    state = np.empty((n_steps + 1, N_STATE))
    control = np.empty((n_steps + 1, 2))
    gain = np.zeros((2, 6))
    every = max(1, int(round(gain_interval_s / dt_s)))
    for k in range(n_steps):
        t = k * dt_s
        xr, ur = x_opt(t), u_opt(t)
        if k % every == 0:
            gain = _lqr_gain(m, xr, np.clip(ur, lower, upper), dt_s, n_sub)
        u = np.clip(ur - gain @ (x - xr), lower, upper)
        state[k], control[k] = x, u
        x = _step(m, x, u, dt_s, n_sub)
    state[n_steps] = x
    control[n_steps] = control[n_steps - 1]
    return tabulate(state, control, dt_s, airframe, name="min-time-climb", metadata=metadata)


def tabulate(
    state: np.ndarray,
    control: np.ndarray,
    dt_s: float,
    airframe: Airframe,
    *,
    name: str,
    metadata: dict[str, Any] | None = None,
) -> Reference:
    """Derivatives of a run-time trajectory (see the module docstring) packed as a Reference."""

    sd = np.array(
        [state_derivative_nominal(airframe, s, u) for s, u in zip(state, control, strict=True)]
    )
    sdd = np.gradient(sd, dt_s, axis=0)
    v, alpha, theta = state[:, IV], state[:, IALPHA], state[:, ITHETA]
    gamma = theta - alpha
    gamma_dot = state[:, IQ] - sd[:, IALPHA]
    sdd[:, ITHETA] = sd[:, IQ]
    sdd[:, IH] = sd[:, IV] * np.sin(gamma) + v * np.cos(gamma) * gamma_dot
    sdd[:, ID] = sd[:, IV] * np.cos(gamma) - v * np.sin(gamma) * gamma_dot
    meta = dict(metadata or {})
    meta.setdefault("tables_sha256", airframe.tables_sha256)
    return Reference(
        name=name,
        dt_s=float(dt_s),
        state=state,
        state_dot=sd,
        state_ddot=sdd,
        mask=np.ones(N_STATE),
        control=control,
        initial_state=state[0].copy(),
        initial_control=control[0].copy(),
        metadata=meta,
    )


def save_climb_reference(
    reference: Reference, path: str | Path = CLIMB_FILE, manifest_path: str | Path | None = None
) -> tuple[Path, Path]:
    """Write the reference (npz) and its manifest (JSON with the npz's SHA-256) together: both are
    written to temporary files first, then renamed, so an interruption leaves the old pair intact."""

    if reference.control is None:
        raise ValueError(f"reference {reference.name!r} has no controls u*(t) to save with it")
    path = Path(path)
    manifest_path = Path(manifest_path) if manifest_path else path.with_suffix(".json")
    buf = io.BytesIO()
    np.savez_compressed(
        buf,
        dt_s=np.array(reference.dt_s),
        state=reference.state,
        state_dot=reference.state_dot,
        state_ddot=reference.state_ddot,
        control=reference.control,
    )
    data = buf.getvalue()
    manifest = {
        "format_version": CLIMB_FORMAT_VERSION,
        "npz_sha256": hashlib.sha256(data).hexdigest(),
        "name": reference.name,
        "dt_s": reference.dt_s,
        "duration_s": reference.duration_s,
        "state_layout": [
            "velocity_fps",
            "alpha_rad",
            "theta_rad",
            "q_rad_s",
            "altitude_ft",
            "downrange_ft",
        ],
        "control_layout": ["stabilator_rad", "throttle_deg"],
        "metadata": to_jsonable(reference.metadata),
    }
    atomic_write_files({path: data, manifest_path: json.dumps(manifest, indent=2).encode("utf-8")})
    return path, manifest_path


def load_climb_reference(
    path: str | Path | None = None, manifest_path: str | Path | None = None
) -> Reference:
    """Load the climb reference, checking its hash and that it was built on the current tables.

    Args:
        path: The ``.npz``; default the shipped reference.
        manifest_path: Its manifest; default ``path`` with the suffix ``.json`` (as saved by
            ``save_climb_reference``).

    Raises:
        TableFileError: Missing or unreadable file, hash mismatch, other format version, missing
            or misshapen arrays, non-finite values, or tables changed since the reference was
            built (regenerate with ``lucontrol trajopt``).
    """
    if path is None and manifest_path is None:
        return _load_default()
    npz = Path(path) if path is not None else CLIMB_FILE
    return _load(npz, Path(manifest_path) if manifest_path else npz.with_suffix(".json"))


@lru_cache(maxsize=1)
def _load_default() -> Reference:
    return _load(CLIMB_FILE, CLIMB_MANIFEST)


def _load(path: Path, manifest_path: Path) -> Reference:
    if not path.is_file() or not manifest_path.is_file():
        raise TableFileError(
            f"climb reference not found ({path}); regenerate it with `lucontrol trajopt`"
        )
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise TableFileError(
            f"climb reference manifest {manifest_path} is not valid JSON ({exc})"
        ) from exc
    if not isinstance(manifest, dict) or not isinstance(manifest.get("metadata", {}), dict):
        raise TableFileError(
            f"climb reference manifest {manifest_path} must be a JSON object with a 'metadata' "
            "object; regenerate it with `lucontrol trajopt`"
        )
    if manifest.get("format_version") != CLIMB_FORMAT_VERSION:
        raise TableFileError(
            f"climb reference {path} has format_version {manifest.get('format_version')!r}; "
            f"this version reads {CLIMB_FORMAT_VERSION}"
        )
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    if digest != manifest.get("npz_sha256"):
        raise TableFileError(
            f"climb reference {path} does not match its manifest hash: the file is corrupted or "
            "was edited; regenerate it with `lucontrol trajopt`"
        )
    airframe = load_airframe()
    built_on = manifest.get("metadata", {}).get("tables_sha256")
    if built_on != airframe.tables_sha256:
        raise TableFileError(
            "the climb reference was built on other airframe tables; regenerate it with `lucontrol trajopt`"
        )
    arrays = _read_arrays(path)
    state, control = arrays["state"], arrays["control"]
    return Reference(
        name=str(manifest.get("name", "min-time-climb")),
        dt_s=float(arrays["dt_s"]),
        state=state,
        state_dot=arrays["state_dot"],
        state_ddot=arrays["state_ddot"],
        mask=np.ones(N_STATE),
        control=control,
        initial_state=state[0].copy(),
        initial_control=control[0].copy(),
        metadata=dict(manifest.get("metadata", {})),
    )


_ARRAY_KEYS = ("dt_s", "state", "state_dot", "state_ddot", "control")


def _read_arrays(path: Path) -> dict[str, np.ndarray]:
    """The reference's arrays, checked: keys present, shapes (K, 6) / (K, 2) with K >= 2, a
    positive sample interval, every value finite (the compiled look-up has no bounds checks)."""
    arrays = read_npz_arrays(path, _ARRAY_KEYS, "climb reference", "lacks the arrays")
    k = arrays["state"].shape[0] if arrays["state"].ndim == 2 else 0
    expected = {"dt_s": (), "state": (k, N_STATE), "state_dot": (k, N_STATE),
                "state_ddot": (k, N_STATE), "control": (k, 2)}  # fmt: skip
    for key, shape in expected.items():
        if arrays[key].shape != shape or (key == "state" and k < 2):
            raise TableFileError(
                f"climb reference {path}: {key!r} has shape {arrays[key].shape}; expected "
                f"{shape if k >= 2 else '(K, 6) with K >= 2'}"
            )
        if not np.all(np.isfinite(arrays[key])):
            raise TableFileError(f"climb reference {path}: {key!r} holds NaN or infinity")
    if not arrays["dt_s"] > 0.0:
        raise TableFileError(f"climb reference {path}: dt_s must be positive; got {arrays['dt_s']}")
    return arrays
