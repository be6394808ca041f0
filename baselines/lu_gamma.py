"""Controller III on flight path (``lu3-gamma``): Lu's law III with a pitch reference consistent
with the altitude reference.

Why (see ``docs/lu3_diagnosis.md``): law III predicts each controlled variable to second order,
``e(t + Delta) ~ e + Delta e_dot + Delta^2 e_ddot / 2``. For altitude, ``h_ddot`` depends on the
stabilator only through its direct lift (``dh_ddot / d delta_H = qbar S CL_delta cos(gamma) / m``,
trailing edge down lifts), which is opposite to its effect a second later, when the pitching
moment has rotated the aircraft (trailing edge down pitches the nose down and the aircraft
descends). So the law pushes altitude the wrong way, and the Eq. 37 pitch reference, which runs
trim to trim and never asks for the pitch a climb needs, holds it there.

The variant keeps Lu's law III exactly (Eq. 25, ``Delta = 1 s``, derivative feedback) and changes
only the controlled variables and their reference: it controls pitch and speed, with the pitch
reference built from the altitude reference as a flight path,

    gamma_c = asin( clip( (h*_dot + (h* - h) / T_h) / V, -0.5, 0.5 ) ),
    theta*  = alpha + gamma_c,       theta*_dot = q* = (h*_ddot + (h*_dot - h_dot) / T_h) / (V cos gamma),

so that the pitch error is the flight-path error ``gamma - gamma_c`` and the stabilator reaches
altitude through pitch, which the second-order prediction sees with the right sign (through
``q_dot``, ``Cm_delta``). ``T_h`` (default 3 s) is the altitude-error time constant. The
observation handed to law III is the env's with the pitch and pitch-rate references (values,
derivatives, errors) rewritten; everything else is as the env reports it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.lu import LuControllerIII, _env_airframe
from baselines.policy import BasePolicy
from lucontrol_env.model.state import IALPHA, IH, IQ, ITHETA, IV, STATE_OBS_SCALE
from lucontrol_env.sim.observation import (
    DOT_TIME_S,
    ERROR_SCALE,
    OBS_SLICES,
    as_observation_batch,
    decode_observation,
)

_REF, _DOT = OBS_SLICES["reference"].start, OBS_SLICES["reference_dot"].start
_DDOT, _ERR = OBS_SLICES["reference_ddot"].start, OBS_SLICES["error"].start


def flight_path_observation(observation: np.ndarray, altitude_time_s: float) -> np.ndarray:
    """The observation(s) with the pitch reference replaced by the flight-path reference (module
    docstring); shape kept."""
    obs, single = as_observation_batch(observation, np.float64)
    d = decode_observation(obs)
    x, s, sd, sdd = d.state, d.reference, d.reference_dot, d.reference_ddot
    v = np.maximum(x[:, IV], 1.0)
    gamma = x[:, ITHETA] - x[:, IALPHA]
    h_dot = v * np.sin(gamma)
    climb = sd[:, IH] + (s[:, IH] - x[:, IH]) / altitude_time_s
    gamma_c = np.arcsin(np.clip(climb / v, -0.5, 0.5))
    theta_ref = x[:, IALPHA] + gamma_c
    theta_dot = (sdd[:, IH] + (sd[:, IH] - h_dot) / altitude_time_s) / (v * np.cos(gamma))
    out = obs.copy()
    has_h = d.mask[:, IH] > 0.0
    sc_t, sc_q = STATE_OBS_SCALE[ITHETA], STATE_OBS_SCALE[IQ]
    out[has_h, _REF + ITHETA] = theta_ref[has_h] / sc_t
    out[has_h, _DOT + ITHETA] = theta_dot[has_h] * DOT_TIME_S / sc_t
    out[has_h, _DDOT + ITHETA] = 0.0
    out[has_h, _ERR + ITHETA] = (x[has_h, ITHETA] - theta_ref[has_h]) / ERROR_SCALE[ITHETA]
    out[has_h, _REF + IQ] = theta_dot[has_h] / sc_q
    out[has_h, _DOT + IQ] = 0.0
    out[has_h, _DDOT + IQ] = 0.0
    out[has_h, _ERR + IQ] = (x[has_h, IQ] - theta_dot[has_h]) / ERROR_SCALE[IQ]
    out = out.astype(np.float32)
    return out[0] if single else out


class LuGammaPolicy(BasePolicy):
    """Law III controlling pitch (as flight path) and speed; see the module docstring.

    Args:
        altitude_time_s: ``T_h``, s.
        **kwargs: Arguments of ``baselines.lu.LuControllerIII`` (``delta_s`` etc.); the
            controlled variables are ``theta`` and ``V``.
    """

    name = "lu3-gamma"

    def __init__(self, altitude_time_s: float = 3.0, **kwargs: Any) -> None:
        if not (np.isfinite(altitude_time_s) and altitude_time_s > 0.0):
            raise ValueError(f"altitude_time_s must be positive; got {altitude_time_s!r}")
        kwargs.setdefault("controlled", ("theta", "V"))
        self.altitude_time_s = float(altitude_time_s)
        self.law = LuControllerIII(**kwargs)
        self.last_extras: dict[str, np.ndarray] = {}

    def _predict_batch(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        """Law III's actions on the observations with the flight-path pitch reference (float32,
        as the env would report them)."""
        rewritten = flight_path_observation(obs, self.altitude_time_s)
        return self.law._predict_batch(rewritten.astype(np.float64), episode_start)


def make_lu_gamma(env_id: str | None = None, env: Any = None, **kwargs: Any) -> LuGammaPolicy:
    """The ``lu3-gamma`` policy for an env (its nominal tables when at hand)."""
    kwargs.setdefault("airframe", _env_airframe(env))
    return LuGammaPolicy(**kwargs)
