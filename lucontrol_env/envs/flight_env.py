"""The single-aircraft Gymnasium environment: a flight core of one aircraft behind Gymnasium's API."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numba
import numpy as np

from lucontrol_env.envs.config import (
    EPISODE_OPTION_KEYS,
    FlightConfig,
    check_options,
    check_seed,
    single_spaces,
)
from lucontrol_env.envs.render import draw_frame, history_row
from lucontrol_env.model.state import IV
from lucontrol_env.sim.batch_kernel import step_one
from lucontrol_env.sim.core import FlightCore
from lucontrol_env.sim.kernel import STATUS_BAD_ACTION, STATUS_CRASH, STATUS_OK, STATUS_REASONS
from lucontrol_env.sim.layout import FLIGHT, N_STEP_VALUES
from lucontrol_env.sim.metrics import (
    episode_summary,
)
from lucontrol_env.tasks.references import Reference

__all__ = ["LuFlightEnv"]


#: Attributes that are views of the core's arrays (rebuilt on unpickling, never pickled).
_BOUND_KEYS = ("_table_array", "_flights", "_all_obs", "_values", "_obs")


class LuFlightEnv(gym.Env):
    """Longitudinal flight of the HPA-class fighter along a reference trajectory.

    See the README and ``lucontrol_env.sim.observation`` / ``lucontrol_env.sim.kernel`` for
    the observation layout, the action map and the reward. Subclasses only build the reference.

    Args:
        reference: The reference trajectory (and nominal initial state).
        perturbation: Offsets of the initial state, keys ``velocity_fps, alpha_deg, theta_deg,
            q_deg_s, altitude_ft``.
        wind: ``None``, ``"paper"`` (Eq. 32) or a profile (see ``lucontrol_env.model.wind.make_wind``).
            With wind the initial airspeed is the nominal (inertial) speed minus the wind.
        aero_scale: Truth-model factor(s) on CL, CD, Cm (``1.3`` or ``0.7`` for the paper's +-30 %).
        control_dt_s: Control interval (s), in [1e-4, 1] (default
            ``DEFAULT_CONTROL_DT_S``); integration sub-steps are at
            most 0.02 s (``lucontrol_env.model.integrate.MAX_SUBSTEP_S``).
        randomisation: ``None``, ``"paper"``, or a ``RandomisationSpec`` drawn at every reset
            (an explicit ``reset(options=...)`` overrides it for that episode).
        render_mode: ``None`` or ``"rgb_array"``.
        stabilator_rate_limit_deg_s: Optional rate limit (the original model's 24 deg/s); off by default.
        engine_lag_s: Optional first-order engine time constant; off by default.
        ground_altitude_ft: The ground (ft, Eq. 21 datum); the flight crashes below it. Default
            ``lucontrol_env.sim.kernel.GROUND_ALTITUDE_FT`` (-35 ft, the runway under the 35 ft
            screen height); ``None``: no ground, as in the paper's simulation (the flight ends only
            on leaving the state envelope, ``lucontrol_env.model.state.STATE_LOWER``).
        airframe: Model tables; default the shipped ones.

    All arguments are checked and kept by ``FlightConfig``
    (``env.config``); the aircraft flies in a ``FlightCore`` of one
    (``env.core``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, reference: Reference, **kwargs: Any) -> None:
        self._setup(FlightConfig.build(reference, **kwargs))

    def _setup(self, config: FlightConfig) -> None:
        self.config = config
        self.reference = config.reference
        self.airframe = config.airframe
        self.control_dt_s = config.control_dt_s
        self.perturbation = config.perturbation
        self.wind = config.wind
        self.aero_scale = config.aero_scale
        self.randomisation = config.randomisation
        self.render_mode = config.render_mode
        self.rate_limit_rad_s = config.rate_limit_rad_s
        self.engine_lag_s = config.engine_lag_s
        self.ground_altitude_ft = config.ground_altitude_ft
        self.max_episode_steps = config.max_episode_steps
        self.core = FlightCore(config.airframe, config.reference, config.flight_setup(), 1)
        self.n_substeps = self.core.setup.n_substeps
        self.observation_space, self.action_space = single_spaces()
        self._steps = 0
        self._done = True
        self._episode_wind = self.wind
        self._episode_scale = self.aero_scale
        self._episode_perturbation = self.perturbation
        self._history: list[tuple[float, ...]] = []
        self._bind()

    def _bind(self) -> None:
        """Views into the core's arrays that every step reads (rebuilt, never pickled)."""
        core = self.core
        # the compiled one-aircraft step (sim.batch_kernel.step_one) reads these arrays of the core
        self._table_array, self._flights, self._all_obs = core.table.table, core.flights, core.obs
        row = core.flights[0]
        self._values = row[FLIGHT.out][:N_STEP_VALUES]  # the step's outputs that are numbers
        self._obs = self.core.obs[0]

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for key in _BOUND_KEYS:
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind()

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a flight; ``options`` may set ``perturbation``, ``wind``, ``aero_scale`` for it."""
        options = check_options(options, EPISODE_OPTION_KEYS)
        super().reset(seed=check_seed(seed))  # an int, also NumPy's; checked before any change
        pert, wind, scale = self.config.draw_episode(lambda: self.np_random, options)
        core = self.core
        status = int(
            core.start(
                np.zeros(1, dtype=np.int64), pert.offset_vector()[None], [core.wind_row(wind)],
                np.asarray(scale, dtype=np.float64)[None],
            )[0]
        )  # fmt: skip
        if status != STATUS_OK:
            # Nothing has changed yet: a flight in progress goes on as before.
            raise ValueError(
                f"the perturbed initial state is not flyable ({STATUS_REASONS[status]}); "
                f"perturbation {pert.as_dict()}"
            )
        self._episode_perturbation, self._episode_wind, self._episode_scale = pert, wind, scale
        self._steps = 0
        self._done = False
        self._history = [self._history_row()] if self.render_mode else []
        info = {
            "perturbation": pert.as_dict(),
            "wind": ["none", "paper", "profile"][wind.kind],
            "aero_scale": np.array(scale, dtype=np.float64),  # (3,): vector envs stack it
        }
        return core.obs[0].copy(), info

    def compile_kernels(
        self, *, start: bool = True, step: bool = True, action_dtype: Any = np.float32
    ) -> None:
        """Compile the flight core's kernels now, without flying or changing the env: the start
        of a flight (``reset``'s) and the step for actions of ``action_dtype`` (float32, the
        policies' and SB3's, or float64: each has its own specialisation)."""
        if start:
            self.core.compile_start()
        if step:
            action = np.zeros(2, dtype=np.dtype(action_dtype))
            arrays = (self._table_array, self._flights, self._all_obs, action)
            step_one.compile(tuple(numba.typeof(a) for a in arrays))

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Fly one control interval. Raises ValueError on a NaN/inf or wrongly shaped action."""
        if self._done:
            if self._steps == 0:
                raise RuntimeError("no flight in progress: call reset() (successfully) first")
            raise RuntimeError("the episode has ended: call reset() before step()")
        a = action
        if not (
            # float64 and float32 (converted exactly in the step) have compiled specialisations
            type(a) is np.ndarray and a.shape == (2,) and a.dtype.char in "fd" and a.dtype.isnative
        ):
            a = _as_action(action)
        status = step_one(self._table_array, self._flights, self._all_obs, a)
        if status == STATUS_BAD_ACTION:
            raise ValueError(
                f"action contains NaN or infinity: {np.asarray(a, dtype=np.float64).tolist()}"
            )
        self._steps += 1
        terminated = status != STATUS_OK
        truncated = (not terminated) and self._steps >= self.max_episode_steps
        reward, r_h, r_theta, r_v, r_smooth, r_terminal, time_s, e_max, e_bar, clipped = (
            self._values.tolist()
        )
        info: dict[str, Any] = {
            "time_s": time_s,
            "reward_altitude": r_h,
            "reward_pitch": r_theta,
            "reward_velocity": r_v,
            "reward_smoothness": r_smooth,
            "reward_terminal": r_terminal,
            "clipped_actions": int(clipped),
            # The benchmark metrics of the flight so far, in every step's info, so that they are
            # there however the episode ends (also on a max_episode_steps truncation by an outer
            # TimeLimit, where SB3's Monitor reads them through info_keywords).
            "E_max_ft": e_max,
            "E_bar_ft": e_bar,
            "crashed": status == STATUS_CRASH,
            "departed": terminated and status != STATUS_CRASH,
        }
        if self.render_mode:
            self._history.append(self._history_row())
        if terminated or truncated:
            self._done = True
            info["termination_reason"] = STATUS_REASONS[status] or "end of reference"
            info["episode_metrics"] = self.episode_metrics(status)
        return self._obs.copy(), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """An instrument-style RGB frame: altitude against reference, attitude, controls."""
        if self.render_mode != "rgb_array":
            return None
        m = self.core.action_map
        return draw_frame(
            np.asarray(self._history), self.reference.duration_s, self._actuator, m.lower, m.upper
        )

    # ------------------------------------------------------------------ helpers
    @property
    def state(self) -> np.ndarray:
        """A copy of the current physical state (internal units)."""
        return self._x.copy()

    @property
    def time_s(self) -> float:
        """Time since the start of the episode."""
        return self._steps * self.control_dt_s

    @property
    def _x(self) -> np.ndarray:
        return self.core.flights[0, FLIGHT.x]

    @property
    def _actuator(self) -> np.ndarray:
        return self.core.flights[0, FLIGHT.actuator]

    @property
    def _prev_action(self) -> np.ndarray:
        return self.core.flights[0, FLIGHT.previous_action]

    @property
    def _lower(self) -> np.ndarray:
        return self.core.action_map.lower

    @property
    def _upper(self) -> np.ndarray:
        return self.core.action_map.upper

    def episode_metrics(self, status: int = STATUS_OK) -> dict[str, Any]:
        """Metrics of the flight so far (complete at episode end)."""
        return episode_summary(
            self.core.flights[0, FLIGHT.metrics], status, self.reference.duration_s,
            bool(self.reference.mask[IV]),
        )  # fmt: skip

    def _history_row(self) -> tuple[float, ...]:
        return history_row(self.core, 0, self.time_s)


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
