"""The single-aircraft Gymnasium environment: a thin stateful shell over the compiled kernel."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from lucontrol_env.model.airframe import Airframe, load_airframe
from lucontrol_env.model.integrate import substeps_for
from lucontrol_env.model.state import IH, IV, STATE_LOWER, STATE_UPPER
from lucontrol_env.model.wind import make_wind
from lucontrol_env.sim.kernel import (
    GROUND_ALTITUDE_FT,
    METRIC_CLIPPED,
    METRIC_EINT,
    METRIC_EMAX,
    METRIC_MACH,
    METRIC_TIME,
    PARAM_DT,
    PARAM_DURATION,
    PARAM_GROUND,
    PARAM_LAG,
    PARAM_MAX_STEPS,
    PARAM_RATE,
    PARAM_REF_DT,
    PARAM_SUBSTEPS,
    ROW_ACTUATOR,
    ROW_METRICS,
    ROW_PREVIOUS,
    ROW_SCALE,
    ROW_TERMS,
    ROW_X,
    SINGLE_LEN,
    SINGLE_PARAMS,
    SINGLE_STEPS,
    SINGLE_WIND_KIND,
    SINGLE_WORK,
    SLOT_WIND_ALTITUDE,
    SLOT_WIND_FPS,
    STATUS_BAD_ACTION,
    STATUS_CRASH,
    STATUS_OK,
    STATUS_REASONS,
    flight_status,
    shared_table,
    single_env_step,
)
from lucontrol_env.sim.observation import OBS_BOUND, OBS_DIM, encode_into
from lucontrol_env.tasks.references import Reference
from lucontrol_env.tasks.scenarios import (
    Perturbation,
    RandomisationSpec,
    parse_aero_scale,
    parse_perturbation,
    parse_randomisation,
)

CHALLENGE_ALTITUDE_LIMIT_FT = 50.0
CHALLENGE_MACH_LIMIT = 0.01
_DEG = np.pi / 180.0
#: Attributes bound to this env's memory (rebuilt on unpickling, never pickled).
_BOUND_KEYS = ("_table", "_x", "_actuator", "_prev_action", "_metrics", "_terms", "_work")
_OPTION_KEYS = ("perturbation", "wind", "aero_scale")


def episode_summary(
    metrics: np.ndarray, status: int, duration_s: float, has_mach_reference: bool
) -> dict[str, Any]:
    """The metrics reported at episode end (Eq. 23 for E_bar, over the time flown)."""
    flown = float(metrics[METRIC_TIME])
    e_max = float(metrics[METRIC_EMAX])
    mach_err = float(metrics[METRIC_MACH]) if has_mach_reference else 0.0
    finished = status == STATUS_OK
    return {
        "E_max_ft": e_max,
        "E_bar_ft": float(metrics[METRIC_EINT]) / flown if flown > 0 else 0.0,
        "max_mach_error": mach_err,
        "within_challenge_limits": bool(
            finished and e_max <= CHALLENGE_ALTITUDE_LIMIT_FT and mach_err <= CHALLENGE_MACH_LIMIT
        ),
        "crashed": status == STATUS_CRASH,
        "departed": status not in (STATUS_OK, STATUS_CRASH),
        "finished": finished,
        "reason": STATUS_REASONS[status] or "end of reference",
        "time_flown_s": flown,
        "duration_s": duration_s,
        "clipped_actions": int(metrics[METRIC_CLIPPED]),
    }


def running_metrics(metrics: np.ndarray, status: int) -> dict[str, Any]:
    """E_max and E_bar (Eq. 23, over the time flown) in ft of the flight so far, and whether it
    crashed or departed: the keys SB3's ``Monitor`` records (``info_keywords``)."""
    flown = float(metrics[METRIC_TIME])
    return {
        "E_max_ft": float(metrics[METRIC_EMAX]),
        "E_bar_ft": float(metrics[METRIC_EINT]) / flown if flown > 0 else 0.0,
        "crashed": status == STATUS_CRASH,
        "departed": status not in (STATUS_OK, STATUS_CRASH),
    }


def parse_ground(ground_altitude_ft: Any) -> float | None:
    """Check the ``ground_altitude_ft`` option: a finite altitude in ft, or ``None`` (no ground).

    Raises:
        ValueError: If it is neither, or lies outside the state envelope's altitude range.
    """
    if ground_altitude_ft is None:
        return None
    lo, hi = float(STATE_LOWER[IH]), float(STATE_UPPER[IH])
    message = (
        f"ground_altitude_ft must be a number of ft in [{lo:g}, {hi:g}] or None (no ground); "
        f"got {ground_altitude_ft!r}"
    )
    try:
        value = float(ground_altitude_ft)
    except (TypeError, ValueError) as exc:
        raise ValueError(message) from exc
    if not (np.isfinite(value) and lo <= value <= hi):
        raise ValueError(message)
    return value


def ground_param(ground_altitude_ft: float | None) -> float:
    """The kernel's ``PARAM_GROUND``: the ground in ft, ``-inf`` for no ground."""
    return -np.inf if ground_altitude_ft is None else float(ground_altitude_ft)


class LuFlightEnv(gym.Env):
    """Longitudinal flight of the HPA-class fighter along a reference trajectory.

    See the README and :mod:`lucontrol_env.sim.observation` / :mod:`lucontrol_env.sim.kernel` for the
    observation layout, the action map and the reward. Subclasses only build the reference.

    Args:
        reference: The reference trajectory (and nominal initial state).
        perturbation: Offsets of the initial state, keys ``velocity_fps, alpha_deg, theta_deg,
            q_deg_s, altitude_ft``.
        wind: ``None``, ``"paper"`` (Eq. 32) or a profile (see :func:`lucontrol_env.model.wind.make_wind`).
            With wind the initial airspeed is the nominal (inertial) speed minus the wind.
        aero_scale: Truth-model factor(s) on CL, CD, Cm (``1.3`` or ``0.7`` for the paper's +-30 %).
        control_dt_s: Control interval (s), in (0, 1]; integration sub-steps are at most 0.02 s
            (:data:`lucontrol_env.model.integrate.MAX_SUBSTEP_S`).
        randomisation: ``None``, ``"paper"``, or a :class:`RandomisationSpec` drawn at every reset
            (an explicit ``reset(options=...)`` overrides it for that episode).
        render_mode: ``None`` or ``"rgb_array"``.
        stabilator_rate_limit_deg_s: Optional rate limit (the original model's 24 deg/s); off by default.
        engine_lag_s: Optional first-order engine time constant; off by default.
        ground_altitude_ft: The ground (ft, Eq. 21 datum); the flight crashes below it. Default
            :data:`lucontrol_env.sim.kernel.GROUND_ALTITUDE_FT` (-35 ft, the runway under the 35 ft
            screen height); ``None``: no ground, as in the paper's simulation (the flight ends only
            on leaving the state envelope, :data:`lucontrol_env.model.state.STATE_LOWER`).
        airframe: Model tables; default the shipped ones.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(
        self,
        reference: Reference,
        *,
        perturbation: dict | Perturbation | None = None,
        wind: Any = None,
        aero_scale: Any = None,
        control_dt_s: float = 0.02,
        randomisation: Any = None,
        render_mode: str | None = None,
        stabilator_rate_limit_deg_s: float | None = None,
        engine_lag_s: float | None = None,
        ground_altitude_ft: float | None = GROUND_ALTITUDE_FT,
        airframe: Airframe | None = None,
    ) -> None:
        if not isinstance(reference, Reference):
            raise ValueError(f"reference must be a Reference; got {type(reference).__name__}")
        try:
            dt = float(control_dt_s)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"control_dt_s must be a number in (0, 1] s; got {control_dt_s!r}"
            ) from exc
        if not (np.isfinite(dt) and 0.0 < dt <= 1.0):
            raise ValueError(f"control_dt_s must be in (0, 1] s; got {control_dt_s!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array'; got {render_mode!r}")
        self.reference = reference
        self.airframe = airframe or load_airframe()
        self.control_dt_s = dt
        self.n_substeps = substeps_for(dt)
        self.perturbation = parse_perturbation(perturbation)
        self.wind = make_wind(wind)
        self.aero_scale = parse_aero_scale(aero_scale)
        self.randomisation: RandomisationSpec | None = parse_randomisation(randomisation)
        self.render_mode = render_mode
        self.rate_limit_rad_s = (
            _positive_or_zero(stabilator_rate_limit_deg_s, "stabilator_rate_limit_deg_s") * _DEG
        )
        self.engine_lag_s = _positive_or_zero(engine_lag_s, "engine_lag_s")
        self.ground_altitude_ft = parse_ground(ground_altitude_ft)
        self.max_episode_steps = int(np.ceil(reference.duration_s / dt - 1e-9))

        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = spaces.Box(
            -OBS_BOUND, OBS_BOUND, shape=(OBS_DIM,), dtype=np.float32
        )
        self._lower = self.airframe.control_lower
        self._upper = self.airframe.control_upper
        self._ref_state = np.ascontiguousarray(reference.state)
        self._ref_dot = np.ascontiguousarray(reference.state_dot)
        self._ref_ddot = np.ascontiguousarray(reference.state_ddot)
        self._mask = np.ascontiguousarray(reference.mask, dtype=np.float64)
        # The compiled step reads the shared arrays through one table and keeps the state in one
        # buffer (layout in lucontrol_env.sim.kernel); the attributes below are views into it.
        self._buf = np.zeros(SINGLE_LEN)
        self._episode_wind = self.wind
        self._bind_buffer()
        params = self._buf[SINGLE_PARAMS:]
        params[PARAM_DT] = dt
        params[PARAM_SUBSTEPS] = self.n_substeps
        params[PARAM_RATE] = self.rate_limit_rad_s
        params[PARAM_LAG] = self.engine_lag_s
        params[PARAM_REF_DT] = reference.dt_s
        params[PARAM_DURATION] = reference.duration_s
        params[PARAM_MAX_STEPS] = self.max_episode_steps
        params[PARAM_GROUND] = ground_param(self.ground_altitude_ft)
        self._obs = np.zeros(OBS_DIM, dtype=np.float32)
        self._t = 0.0
        self._steps = 0
        self._done = True
        self._episode_scale = self.aero_scale
        self._episode_perturbation = self.perturbation
        self._history: list[tuple[float, ...]] = []

    def _bind_buffer(self) -> None:
        """Build the compiled step's table of shared arrays and the views into the state buffer.

        The table holds the addresses of this env's own arrays, so it is rebuilt (never copied)
        when the env is unpickled or deep-copied.
        """
        self._table = shared_table(
            self.airframe.arrays, self._ref_state, self._ref_dot, self._ref_ddot, self._mask,
            self._lower, self._upper,
        )  # fmt: skip
        b = self._buf
        self._x = b[ROW_X : ROW_X + 6]
        self._actuator = b[ROW_ACTUATOR : ROW_ACTUATOR + 2]
        self._prev_action = b[ROW_PREVIOUS : ROW_PREVIOUS + 2]
        self._metrics = b[ROW_METRICS : ROW_METRICS + 6]
        self._terms = b[ROW_TERMS : ROW_TERMS + 6]
        self._work = b[SINGLE_WORK : SINGLE_WORK + 30].reshape(5, 6)
        w = self._episode_wind
        self._table.set(SLOT_WIND_ALTITUDE, np.ascontiguousarray(w.altitude_ft, dtype=np.float64))
        self._table.set(SLOT_WIND_FPS, np.ascontiguousarray(w.wind_fps, dtype=np.float64))

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for key in _BOUND_KEYS:
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind_buffer()

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a flight; ``options`` may set ``perturbation``, ``wind``, ``aero_scale`` for it."""
        super().reset(seed=seed)
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(
                f"reset options must be a dict with keys among {list(_OPTION_KEYS)}; "
                f"got {type(options).__name__}"
            )
        options = dict(options or {})
        unknown = sorted(set(options) - set(_OPTION_KEYS))
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; allowed: {list(_OPTION_KEYS)}")
        pert, wind, scale = self.perturbation, self.wind, self.aero_scale
        if self.randomisation is not None:
            pert, wind_on, scale = self.randomisation.sample(self.np_random)
            wind = make_wind("paper" if wind_on else None)
        if "perturbation" in options:
            pert = parse_perturbation(options["perturbation"])
        if "wind" in options:
            wind = make_wind(options["wind"])
        if "aero_scale" in options:
            scale = parse_aero_scale(options["aero_scale"])
        x = self.reference.initial_state + pert.offset_vector()
        w0, _ = wind.at(x[IH])
        x[IV] -= w0
        status = flight_status(self.airframe.arrays, x, ground_param(self.ground_altitude_ft))
        if status != STATUS_OK:
            # Nothing has changed yet: a flight in progress goes on as before.
            raise ValueError(
                f"the perturbed initial state is not flyable ({STATUS_REASONS[status]}); "
                f"perturbation {pert.as_dict()}"
            )
        self._episode_perturbation, self._episode_wind, self._episode_scale = pert, wind, scale
        self._x[:] = x
        u0 = np.clip(self.reference.initial_control, self._lower, self._upper)
        self._actuator[:] = u0
        self._prev_action[:] = 2.0 * (u0 - self._lower) / (self._upper - self._lower) - 1.0
        self._metrics[:] = 0.0
        self._t = 0.0
        self._steps = 0
        self._done = False
        self._buf[SINGLE_STEPS] = 0.0
        self._buf[SINGLE_WIND_KIND] = wind.kind
        self._buf[ROW_SCALE : ROW_SCALE + 3] = scale
        self._table.set(
            SLOT_WIND_ALTITUDE, np.ascontiguousarray(wind.altitude_ft, dtype=np.float64)
        )
        self._table.set(SLOT_WIND_FPS, np.ascontiguousarray(wind.wind_fps, dtype=np.float64))
        s, sd, sdd = self.reference.at(0.0)
        self._metrics[4] = abs((x[IH] - s[IH]) * self._mask[IH])
        self._metrics[METRIC_EMAX] = self._metrics[4]
        encode_into(
            x, s, sd, sdd, self._mask, self._prev_action, 0.0, self.reference.duration_s, self._obs
        )
        self._history = [self._history_row(s)] if self.render_mode else []
        info = {
            "perturbation": pert.as_dict(),
            "wind": ["none", "paper", "profile"][wind.kind],
            "aero_scale": np.array(scale, dtype=np.float64),  # (3,): vector envs stack it
        }
        return self._obs.copy(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Fly one control interval. Raises ValueError on a NaN/inf or wrongly shaped action."""
        if self._done:
            if self._steps == 0:
                raise RuntimeError("no flight in progress: call reset() (successfully) first")
            raise RuntimeError("the episode has ended: call reset() before step()")
        a = action
        if not (
            # float64 only: one compiled specialisation (float32 actions are converted, exactly)
            type(a) is np.ndarray and a.shape == (2,) and a.dtype.char == "d" and a.dtype.isnative
        ):
            a = _as_action(action)
        status = single_env_step(self._table.table, self._buf, self._obs, a)
        if status == STATUS_BAD_ACTION:
            raise ValueError(
                f"action contains NaN or infinity: {np.asarray(a, dtype=np.float64).tolist()}"
            )
        self._steps += 1
        self._t = self._steps * self.control_dt_s
        terminated = status != STATUS_OK
        truncated = (not terminated) and self._steps >= self.max_episode_steps
        reward, r_h, r_theta, r_v, r_smooth, r_terminal = self._terms.tolist()
        info: dict[str, Any] = {
            "time_s": self._t,
            "reward_altitude": r_h,
            "reward_pitch": r_theta,
            "reward_velocity": r_v,
            "reward_smoothness": r_smooth,
            "reward_terminal": r_terminal,
            "clipped_actions": int(self._metrics[METRIC_CLIPPED]),
            # The benchmark metrics of the flight so far, in every step's info, so that they are
            # there however the episode ends (also on a max_episode_steps truncation by an outer
            # TimeLimit, where SB3's Monitor reads them through info_keywords).
            **running_metrics(self._metrics, status),
        }
        if self.render_mode:
            self._history.append(self._history_row(self.reference.at(self._t)[0]))
        if terminated or truncated:
            self._done = True
            info["termination_reason"] = STATUS_REASONS[status] or "end of reference"
            info["episode_metrics"] = self.episode_metrics(status)
        return self._obs.copy(), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """An instrument-style RGB frame: altitude against reference, attitude, controls."""
        if self.render_mode != "rgb_array":
            return None
        from lucontrol_env.envs.render import draw_frame

        return draw_frame(
            np.asarray(self._history),
            self.reference.duration_s,
            self._actuator,
            self._lower,
            self._upper,
        )

    # ------------------------------------------------------------------ helpers
    @property
    def state(self) -> np.ndarray:
        """A copy of the current physical state (internal units)."""
        return self._x.copy()

    @property
    def time_s(self) -> float:
        """Time since the start of the episode."""
        return self._t

    def episode_metrics(self, status: int = STATUS_OK) -> dict[str, Any]:
        """Metrics of the flight so far (complete at episode end)."""
        return episode_summary(
            self._metrics, status, self.reference.duration_s, bool(self._mask[IV])
        )

    def _history_row(self, s: np.ndarray) -> tuple[float, ...]:
        x = self._x
        return (self._t, x[IH], s[IH], x[2], x[1], self._actuator[0], self._actuator[1])


def _as_action(action: Any) -> np.ndarray:
    """An action as a float64 array of shape (2,); ValueError naming the problem otherwise."""
    raw = np.asarray(action)
    if raw.dtype.kind not in "biuf":
        raise ValueError(
            f"action must be two real numbers, shape (2,) (stabilator, throttle in [-1, 1]); "
            f"got dtype {raw.dtype} ({action!r})"
        )
    a = raw.astype(np.float64)
    if a.shape != (2,):
        a = a.reshape(-1) if a.size == 2 else a
        if a.shape != (2,):
            raise ValueError(
                f"action must have shape (2,) (stabilator, throttle in [-1, 1]); got {np.shape(action)}"
            )
    return a


def _positive_or_zero(value: float | None, name: str) -> float:
    if value is None:
        return 0.0
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a positive number or None; got {value!r}") from exc
    if not np.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be a positive number or None; got {value!r}")
    return v
