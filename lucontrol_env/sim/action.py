"""The action map, written once: ``a`` in [-1, 1]^2 <-> ``u = (stabilator_rad, throttle_deg)``.

Every environment, policy and replay maps between the normalised action and the controls here:

    u = lower + (a + 1) / 2 * (upper - lower),        a = 2 (u - lower) / (upper - lower) - 1

with the actuator limits ``lower``, ``upper`` of the airframe (stabilator -25 / +15 deg, throttle
20 / 135 deg on the shipped one), read by ``ActionMap.of`` and nowhere else. The action is
clipped into [-1, 1] before it is mapped (the clipped entries are counted by the environments).
``action_entries`` lists the entries with their controls' ranges (the docs' action table).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

#: Number of controls (stabilator, throttle) and of action entries.
N_ACTIONS = 2
#: Every action entry lies in [-ACTION_BOUND, ACTION_BOUND].
ACTION_BOUND = 1.0
#: Each action entry's control, its display unit and the factor from its internal unit to it.
CONTROLS: tuple[tuple[str, str, str, float], ...] = (
    (
        "stabilator",
        "stabilator deflection, positive trailing edge down",
        "deg",
        float(180.0 / np.pi),
    ),
    ("throttle", "throttle, power-lever angle", "deg", 1.0),
)


@dataclass(frozen=True)
class ActionMap:
    """The affine map between actions in [-1, 1] and controls within the actuator limits.

    Attributes:
        lower: Lower limits ``(stabilator_rad, throttle_deg)``, float64 (2,).
        upper: Upper limits, float64 (2,).
    """

    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def of(cls, airframe: Any) -> ActionMap:
        """The action map of an airframe's actuator limits (the one reader of those limits)."""
        return cls(
            np.ascontiguousarray(airframe.control_lower, dtype=np.float64),
            np.ascontiguousarray(airframe.control_upper, dtype=np.float64),
        )

    def to_control(self, action: Any) -> np.ndarray:
        """Controls ``u`` (..., 2) of actions ``a`` (..., 2), ``a`` clipped into [-1, 1] first."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return self.lower + 0.5 * (a + 1.0) * (self.upper - self.lower)

    def to_action(self, control: Any) -> np.ndarray:
        """Actions ``a`` (..., 2) of controls ``u`` (..., 2); not clipped."""
        u = np.asarray(control, dtype=np.float64)
        return 2.0 * (u - self.lower) / (self.upper - self.lower) - 1.0

    def clip_control(self, control: Any) -> np.ndarray:
        """Controls clipped into the actuator limits."""
        return np.clip(np.asarray(control, dtype=np.float64), self.lower, self.upper)


@njit(cache=True, inline="always")
def clip_and_map(
    action: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    command: np.ndarray,
    clipped_action: np.ndarray,
) -> int:
    """Compiled ``ActionMap.to_control``: clip ``action`` into [-1, 1] (into
    ``clipped_action``), write the controls into ``command``; return how many entries were clipped."""
    n = 0
    for i in range(N_ACTIONS):
        a = action[i]
        if a > 1.0:
            a = 1.0
            n += 1
        elif a < -1.0:
            a = -1.0
            n += 1
        clipped_action[i] = a
        command[i] = lower[i] + 0.5 * (a + 1.0) * (upper[i] - lower[i])
    return n


@dataclass(frozen=True)
class ActionEntry:
    """One entry of the action and the control it sets.

    Attributes:
        index: Position in the action vector.
        name: The control's name.
        content: What the control is.
        low: Lower bound of the entry in the action space.
        high: Upper bound of the entry in the action space.
        unit: Unit of the control (as people read it).
        control_low: The control at ``low`` (the actuator's lower limit), in ``unit``.
        control_high: The control at ``high``, in ``unit``.
    """

    index: int
    name: str
    content: str
    low: float
    high: float
    unit: str
    control_low: float
    control_high: float


def action_entries(action_map: ActionMap) -> tuple[ActionEntry, ...]:
    """Every entry of the action with the range of its control under ``action_map`` (the source
    of the docs' action table)."""
    return tuple(
        ActionEntry(i, name, content, -ACTION_BOUND, ACTION_BOUND, unit,
                    float(action_map.lower[i]) * k, float(action_map.upper[i]) * k)
        for i, (name, content, unit, k) in enumerate(CONTROLS)
    )  # fmt: skip
