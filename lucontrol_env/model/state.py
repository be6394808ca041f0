"""One source of truth for the state layout.

The longitudinal state is ``x = (V, alpha, theta, q, h, d)``. Internally angles are radians; the
table below also gives the unit people read, the scale used to bring each variable to order one in
the observation, and the envelope bounds outside which the flight counts as a departure.

The paper's partition (Eq. 22) is ``x1 = (theta, h, d)`` (kinematics, Eqs. 17, 19, 20) and
``x2 = (V, alpha, q)`` (dynamics, Eqs. 15, 16, 18); ``X1_INDEX`` and ``X2_INDEX`` index it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StateVariable:
    """One state variable.

    Attributes:
        name: Identifier with its internal unit, e.g. ``"velocity_fps"``.
        symbol: Symbol used in the paper.
        unit: Internal unit.
        display_unit: Unit shown to people (degrees for angles).
        to_display: Factor from the internal unit to the display unit.
        obs_scale: Internal value divided by this is order one in the observation.
        lower: Lower envelope bound (internal unit); below it the flight has departed.
        upper: Upper envelope bound (internal unit).
    """

    name: str
    symbol: str
    unit: str
    display_unit: str
    to_display: float
    obs_scale: float
    lower: float
    upper: float


_DEG = float(np.pi / 180.0)

STATE_VARIABLES: tuple[StateVariable, ...] = (
    StateVariable("velocity_fps", "V", "ft/s", "ft/s", 1.0, 1000.0, 50.0, 3000.0),
    StateVariable("alpha_rad", "alpha", "rad", "deg", 1.0 / _DEG, 0.5, -30.0 * _DEG, 90.0 * _DEG),
    StateVariable("theta_rad", "theta", "rad", "deg", 1.0 / _DEG, 1.0, -np.pi, np.pi),
    StateVariable("q_rad_s", "q", "rad/s", "deg/s", 1.0 / _DEG, 1.0, -3.0, 3.0),
    StateVariable("altitude_ft", "h", "ft", "ft", 1.0, 25000.0, -5000.0, 80000.0),
    StateVariable("downrange_ft", "d", "ft", "ft", 1.0, 500000.0, -1e7, 1e7),
)

STATE_NAMES: tuple[str, ...] = tuple(v.name for v in STATE_VARIABLES)
N_STATE = len(STATE_VARIABLES)
IV, IALPHA, ITHETA, IQ, IH, ID = range(N_STATE)
X1_INDEX = np.array([ITHETA, IH, ID])
X2_INDEX = np.array([IV, IALPHA, IQ])

STATE_OBS_SCALE = np.array([v.obs_scale for v in STATE_VARIABLES])
STATE_LOWER = np.array([v.lower for v in STATE_VARIABLES])
STATE_UPPER = np.array([v.upper for v in STATE_VARIABLES])
STATE_TO_DISPLAY = np.array([v.to_display for v in STATE_VARIABLES])

CONTROL_NAMES: tuple[str, ...] = ("stabilator_rad", "throttle_deg")
ISTAB, ITHROTTLE = 0, 1


def state_markdown_table() -> str:
    """Markdown table of the state layout (for the README and env docstrings)."""
    rows = ["| index | name | symbol | unit | shown as | obs scale | envelope |", "|" + "---|" * 7]
    for i, v in enumerate(STATE_VARIABLES):
        lo, hi = v.lower * v.to_display, v.upper * v.to_display
        rows.append(
            f"| {i} | `{v.name}` | {v.symbol} | {v.unit} | {v.display_unit} | {v.obs_scale:g} |"
            f" [{lo:g}, {hi:g}] {v.display_unit} |"
        )
    return "\n".join(rows)
