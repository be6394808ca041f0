"""Installed thrust of the two engines: the published F100-PW-200 deck, scaled and continued.

Subsonic (Mach <= 1.0, altitude <= 50,000 ft) the thrust of each power setting is the published
installed-thrust deck of the F100-PW-200 (Stevens & Lewis, from NASA TP-1538; data file
``f100_thrust_deck.json``) scaled by one factor, ``k = T_SLS / (2 T_deck(0, 0, max))`` (the paper's
2 x 34,000 lbf over the deck's 20,000 lbf: ``k = 1.7``), so every ratio to sea-level static thrust
is the deck's:

    T(h, M, p) = 2 k T_deck(h, M, p)

Between the deck's grid points the thrust over the pressure ratio ``T / delta(h)`` is linear in
altitude (thrust scales with inlet pressure) and the thrust is linear in Mach.

Above 50,000 ft: ``T(h, M) = T(50,000, M) delta(h) / delta(50,000) L(h)``, with ``L`` the
low-pressure loss of the J79 deck (1 at 50,000 ft, linear to ``high_altitude_thrust_factor_70k`` at
70,000 ft, held above; Bryson, Desai & Hoffman 1969).

Supersonic (Mach > 1.0): maximum and military thrust follow the Mach shape of Mattingly, Heiser &
Pratt (2002) Eqs. 2.54a/b for a low-bypass mixed-flow afterburning turbofan, normalised to the deck
at Mach 1.0 so the table is continuous there:

    T(h, M) = T(h, 1.0) Lambda(h, M) / Lambda(h, 1.0)
    Lambda_max = delta0 [1 - 3.5 max(0, theta0 - TR) / theta0]
    Lambda_mil = 0.6 delta0 [1 - 3.8 max(0, theta0 - TR) / theta0]

with ``theta0 = theta (1 + 0.2 M^2)`` and ``delta0 = delta (1 + 0.2 M^2)^3.5`` (total temperature
and pressure ratios; only their ratio at one altitude enters) and TR the throttle ratio. Idle
thrust above Mach 1.0 holds its Mach-1.0 value (the deck's idle already carries the ram drag).
Military is capped at maximum and idle at military at every point.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lucontrol_env.data.airframe_design import DESIGN, Design
from lucontrol_env.model.atmosphere import pressure_psf, temperature_r

DECK_FILE = Path(__file__).resolve().parent / "f100_thrust_deck.json"
POWERS = ("idle", "military", "max_afterburner")
"""Power settings of the deck, in the order of the power-lever angle."""
DECK_TOP_ALTITUDE_FT = 50_000.0
DECK_TOP_MACH = 1.0


@dataclass(frozen=True, eq=False)
class ThrustDeck:
    """A one-engine installed-thrust deck over (Mach, altitude) per power setting.

    Attributes:
        mach: Mach grid.
        altitude_ft: Altitude grid, ft.
        thrust_lbf: Per power setting (``POWERS``), thrust of one engine, shape
            ``(len(mach), len(altitude_ft))``, lbf.
        source: Citation.
    """

    mach: np.ndarray
    altitude_ft: np.ndarray
    thrust_lbf: dict[str, np.ndarray]
    source: str


def load_deck(path: Path = DECK_FILE) -> ThrustDeck:
    """Read the F100-PW-200 deck (``f100_thrust_deck.json``)."""
    raw = json.loads(Path(path).read_text())
    keys = {
        "idle": "idle_lbf",
        "military": "military_lbf",
        "max_afterburner": "max_afterburner_lbf",
    }
    return ThrustDeck(
        mach=np.asarray(raw["mach"], dtype=float),
        altitude_ft=np.asarray(raw["altitude_ft"], dtype=float),
        thrust_lbf={p: np.asarray(raw[k], dtype=float) for p, k in keys.items()},
        source=raw["source"],
    )


def pressure_ratio(altitude_ft: float) -> float:
    """``delta = p(h) / p(0)`` of the US 1976 atmosphere."""
    return float(pressure_psf(altitude_ft) / pressure_psf(0.0))


def deck_thrust_lbf(deck: ThrustDeck, power: str, altitude_ft: float, mach: float) -> float:
    """One engine's deck thrust inside the deck (Mach 0-1.0, 0-50,000 ft), lbf.

    Linear in Mach; ``T / delta`` linear in altitude between the deck's altitudes.
    """
    if not (0.0 <= mach <= DECK_TOP_MACH + 1e-12 and 0.0 <= altitude_ft <= DECK_TOP_ALTITUDE_FT):
        raise ValueError(f"outside the deck: Mach {mach:g}, {altitude_ft:g} ft")
    table = deck.thrust_lbf[power]
    delta = np.array([pressure_ratio(h) for h in deck.altitude_ft])
    at_mach = np.array([np.interp(mach, deck.mach, table[:, j]) for j in range(delta.size)])
    return float(np.interp(altitude_ft, deck.altitude_ft, at_mach / delta)) * pressure_ratio(
        altitude_ft
    )


def high_altitude_factor(altitude_ft: float, d: Design = DESIGN) -> float:
    """Low-pressure thrust loss: 1 up to 50,000 ft, linear to the 70,000-ft factor, held above."""
    s = np.clip(
        (altitude_ft - d.high_altitude_loss_start_ft) / (70_000.0 - d.high_altitude_loss_start_ft),
        0.0,
        1.0,
    )
    return float(1.0 - s * (1.0 - d.high_altitude_thrust_factor_70k))


def mattingly_lapse(altitude_ft: float, mach: float, power: str, throttle_ratio: float) -> float:
    """Mattingly Eq. 2.54a (maximum) / 2.54b (military) lapse ``Lambda(h, M)``, clipped at 0."""
    theta = temperature_r(altitude_ft) / temperature_r(0.0)
    ram = 1.0 + 0.2 * mach**2
    theta0, delta0 = theta * ram, pressure_ratio(altitude_ft) * ram**3.5
    excess = max(0.0, theta0 - throttle_ratio) / theta0
    if power == "max_afterburner":
        return max(0.0, delta0 * (1.0 - 3.5 * excess))
    if power == "military":
        return max(0.0, 0.6 * delta0 * (1.0 - 3.8 * excess))
    raise ValueError(f"Mattingly's lapse is defined for maximum and military power, not {power!r}")


def engine_thrust_lbf(
    deck: ThrustDeck, power: str, altitude_ft: float, mach: float, d: Design = DESIGN
) -> float:
    """One engine's installed thrust at any altitude and Mach, lbf (module docstring)."""
    scale = d.thrust_sls_max_lbf / (2.0 * deck.thrust_lbf["max_afterburner"][0, 0])
    h_in = min(altitude_ft, DECK_TOP_ALTITUDE_FT)
    m_in = min(mach, DECK_TOP_MACH)
    thrust = scale * deck_thrust_lbf(deck, power, h_in, m_in)
    if altitude_ft > DECK_TOP_ALTITUDE_FT:
        thrust *= (
            pressure_ratio(altitude_ft)
            / pressure_ratio(DECK_TOP_ALTITUDE_FT)
            * high_altitude_factor(altitude_ft, d)
        )
    if mach > DECK_TOP_MACH and power == "max_afterburner":
        thrust *= mattingly_lapse(altitude_ft, mach, power, d.throttle_ratio) / mattingly_lapse(
            altitude_ft, DECK_TOP_MACH, power, d.throttle_ratio
        )
    return thrust


def power_settings_lbf(
    altitude_ft: float, mach: float, deck: ThrustDeck, d: Design = DESIGN
) -> tuple[float, float, float]:
    """Total (two engines) idle, military and maximum thrust, ordered idle <= mil <= max, lbf."""
    t_max = 2.0 * engine_thrust_lbf(deck, "max_afterburner", altitude_ft, mach, d)
    t_mil = min(2.0 * engine_thrust_lbf(deck, "military", altitude_ft, mach, d), t_max)
    t_idle = min(2.0 * engine_thrust_lbf(deck, "idle", altitude_ft, mach, d), t_mil)
    return t_idle, t_mil, t_max


def thrust_table(
    throttle_deg: np.ndarray,
    altitude_ft: np.ndarray,
    mach: np.ndarray,
    d: Design = DESIGN,
    deck: ThrustDeck | None = None,
) -> np.ndarray:
    """Total thrust (lbf) over (throttle, altitude, Mach), linear in power-lever angle.

    Idle -> military over ``throttle_min_deg -> throttle_military_deg`` (dry) and military ->
    maximum over ``throttle_military_deg -> throttle_max_deg`` (afterburner), as the Stevens &
    Lewis F-16 engine model.
    """
    deck = deck or load_deck()
    out = np.empty((throttle_deg.size, altitude_ft.size, mach.size))
    dry_knots = [d.throttle_min_deg, d.throttle_military_deg]
    wet_knots = [d.throttle_military_deg, d.throttle_max_deg]
    for j, h in enumerate(altitude_ft):
        for k, m in enumerate(mach):
            t_idle, t_mil, t_max = power_settings_lbf(float(h), float(m), deck, d)
            dry = np.interp(throttle_deg, dry_knots, [t_idle, t_mil])
            wet = np.interp(throttle_deg, wet_knots, [t_mil, t_max])
            out[:, j, k] = np.where(throttle_deg <= d.throttle_military_deg, dry, wet)
    return out
