"""The aircraft-model page's figures: the thrust model against the F100 deck, and the level-flight
envelope. Regenerate with ``python docs/gen/model_figures.py`` (about 30 s) after a change of the
tables; the PNGs are committed in ``docs/model/``.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from lucontrol_env.data.thrust_model import engine_thrust_lbf, load_deck, power_settings_lbf
from lucontrol_env.figures import pyplot
from lucontrol_env.io import atomic_write_bytes
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.envelope import solve_envelope

OUT = Path(__file__).resolve().parents[1] / "model"
#: Power setting, its title, and its place in ``power_settings_lbf``'s (idle, military, maximum).
POWERS = (
    ("max_afterburner", "full afterburner", 2),
    ("military", "military", 1),
    ("idle", "idle", 0),
)


def _save(fig: object, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)  # type: ignore[attr-defined]
    atomic_write_bytes(path, buf.getvalue())
    print(path)


def thrust_figure() -> None:
    """Two-engine thrust over Mach at the deck's altitudes: the model's power settings (lines,
    ordered idle <= military <= maximum as the tables are) and the scaled deck (points)."""
    plt = pyplot()
    deck = load_deck()
    mach = np.linspace(0.0, 2.5, 126)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), sharex=True)
    for ax, (power, title, k) in zip(axes, POWERS, strict=True):
        for h in deck.altitude_ft:
            t = [power_settings_lbf(float(h), float(m), deck)[k] for m in mach]
            (line,) = ax.plot(mach, np.asarray(t) / 1000.0, label=f"{h:,.0f} ft")
            pts = [2.0 * engine_thrust_lbf(deck, power, float(h), float(m)) for m in deck.mach]
            ax.plot(deck.mach, np.asarray(pts) / 1000.0, "o", ms=3, color=line.get_color())
        ax.set_title(title)
        ax.set_xlabel("Mach")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("thrust, both engines, 1,000 lbf")
    axes[0].legend(fontsize=7)
    fig.suptitle(
        "Thrust: the F100-PW-200 deck scaled to 2 x 34,000 lbf (points) and the model (lines)"
    )
    fig.tight_layout()
    _save(fig, OUT / "thrust_deck.png")


def envelope_figure() -> None:
    """Maximum and minimum level Mach over altitude, full afterburner and military power."""
    plt = pyplot()
    airframe = load_airframe()
    fig, ax = plt.subplots(figsize=(7, 5))
    for throttle, label in ((None, "full afterburner"), (87.0, "military power")):
        env = solve_envelope(airframe, throttle_max_deg=throttle)
        h = env.altitudes_ft / 1000.0
        (line,) = ax.plot(env.max_mach, h, label=f"{label}: maximum level Mach")
        ax.plot(env.min_mach, h, "--", color=line.get_color(), label=f"{label}: minimum")
        if throttle is None:
            ax.axhline(env.absolute_ceiling_ft / 1000.0, color="grey", lw=0.8)
            ax.text(0.15, env.absolute_ceiling_ft / 1000.0 + 0.8,
                    f"absolute ceiling {env.absolute_ceiling_ft:,.0f} ft", fontsize=8)  # fmt: skip
    ax.set_xlabel("Mach")
    ax.set_ylabel("altitude, 1,000 ft")
    ax.set_title("Level-flight envelope (45,000 lb)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    _save(fig, OUT / "envelope.png")


if __name__ == "__main__":
    thrust_figure()
    envelope_figure()
