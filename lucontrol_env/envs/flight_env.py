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

    The task environments (``LuClimbEnv``, ``LuChallengeEnv``, ``LuPointToPointEnv``) only build
    the reference; every section below holds for all of them unless their own docstring says
    otherwise. Each registered id's page in the docs repeats these sections with the action and
    observation tables generated from ``lucontrol_env.sim.action.action_entries`` and
    ``lucontrol_env.sim.observation.observation_entries``.

    ## Description

    The longitudinal (vertical-plane) flight of an HPA-class fighter, 45,000 lb, F-15-sized:
    state x = (V, alpha, theta, q, h, d) (``lucontrol_env.model.state``), tabular aerodynamics
    and thrust interpolated linearly, integrated with RK4 sub-steps of at most 0.02 s. The
    aircraft tracks a reference s(t); the benchmark's metrics are E_max, the largest altitude
    error, and E_bar, the mean altitude error (Eq. 23), over the time flown.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: stabilator and throttle, mapped linearly onto the actuator
    limits (stabilator -25...+15 deg, positive trailing edge down; throttle, the power-lever
    angle, 20...135 deg: idle 20, military 87, full afterburner 135) by
    ``lucontrol_env.sim.action.ActionMap``. Out-of-range actions are clipped and counted in
    ``info["clipped_actions"]``; NaN or infinite actions raise ``ValueError``.

    ## Observation Space

    ``Box(-1000, 1000, (40,), float32)``: the state, the reference with its first and second
    derivatives, the masked tracking error, the reference mask, the previous action, the time and
    the progress, each block scaled to order one (``lucontrol_env.sim.observation``).
    ``lucontrol_env.decode_observation`` turns one (or a batch) back into physical units. It
    carries everything a scripted controller needs, so scripted and learned policies see the same
    thing.

    ## Rewards

    r = 0.6 exp(-|e_h| / 200 ft) + 0.2 exp(-|e_theta| / 5 deg) + 0.2 exp(-|e_V| / 20 ft/s)
    - 0.1 mean(da^2), and -50 on a crash or departure (terms in ``info``). Every tracking term
    is positive, so surviving always pays and crashing early never does. The per-step reward lies
    in [-50.4, 1] whatever the control interval, so compare returns only at equal intervals; the
    benchmark's metrics do not depend on it.

    ## Starting State

    The reference's initial state plus ``perturbation`` (or a draw of ``randomisation``); with
    wind the initial airspeed is the nominal (inertial) speed minus the wind. Without
    randomisation the seed changes nothing.

    ## Episode End

    Termination on a crash (h below ``ground_altitude_ft``, by default -35 ft: h = 0 is Eq. 21's
    start at the 35 ft take-off screen height) or a departure from the state envelope (or Mach
    beyond the tables' 2.5), with the reason in ``info["termination_reason"]``. Truncation at the
    end of the reference. At an episode's end ``info["episode_metrics"]`` holds ``E_max_ft``,
    ``E_bar_ft``, ``max_mach_error``, ``within_challenge_limits`` (+-50 ft and +-0.01 Mach held),
    ``crashed`` and ``departed``; every step's info holds the reward terms, ``time_s``,
    ``clipped_actions`` and the metrics of the flight so far.

    ## Arguments

    - ``reference``: the reference trajectory (and nominal initial state); the task envs build it.
    - ``perturbation``: offsets of the initial state, keys ``velocity_fps, alpha_deg, theta_deg,
      q_deg_s, altitude_ft``.
    - ``wind``: ``None``, ``"paper"`` (Eq. 32: tail wind 80 cos(pi h / 10,000) ft/s below
      25,000 ft) or a profile ``[(altitude_ft, wind_fps), ...]``
      (``lucontrol_env.model.wind.make_wind``).
    - ``aero_scale``: truth-model factor(s) on CL, CD, Cm (``1.3`` or ``0.7`` for the paper's
      +-30 %), one number or three.
    - ``control_dt_s``: control interval in [1e-4, 1] s (default
      ``lucontrol_env.envs.config.DEFAULT_CONTROL_DT_S``, 0.02 s); integration sub-steps are at
      most 0.02 s (``lucontrol_env.model.integrate.MAX_SUBSTEP_S``).
    - ``randomisation``: ``None``, ``"paper"`` (perturbations up to Tables 1-2, wind on half the
      episodes, aero scale 0.7-1.3) or a ``RandomisationSpec`` drawn at every reset; giving
      ``perturbation``, ``wind`` or ``aero_scale`` beside it is refused (give them per episode
      as ``reset(options=...)``, which overrides the draw for that episode).
    - ``render_mode``: ``None`` or ``"rgb_array"`` (an instrument-style frame).
    - ``stabilator_rate_limit_deg_s``: optional rate limit (the original model's 24 deg/s); off
      by default, as in the paper.
    - ``engine_lag_s``: optional first-order engine time constant; off by default.
    - ``ground_altitude_ft``: the ground (ft, Eq. 21 datum); the flight crashes below it. Default
      ``lucontrol_env.sim.kernel.GROUND_ALTITUDE_FT`` (-35 ft, the runway under the 35 ft screen
      height); ``None``: no ground, as in the paper's simulation (the flight ends only on leaving
      the state envelope).
    - ``airframe``: model tables; default the shipped ones.

    ``reset(options=...)`` takes ``perturbation``, ``wind`` and ``aero_scale`` for one episode.
    All arguments are checked and kept by ``lucontrol_env.envs.config.FlightConfig``
    (``env.config``); the aircraft flies in a ``lucontrol_env.sim.core.FlightCore`` of one
    (``env.core``).

    ## Version History

    - v0: the ids as they are. Airframe v1 (the F100 engine deck's thrust tables in place of the
      earlier Mattingly thrust lapse) changed the dynamics under these same ids; they stay
      ``-v0`` because the earlier aircraft was never released. From the first release on, a
      change of the dynamics bumps the id (``lucontrol_env.registration``).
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
