"""Figures in the paper's style: altitude against reference, stabilator, throttle, and Delta."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lucontrol_env.envs.rollout import FlightRecord
from lucontrol_env.figures import pyplot
from lucontrol_env.io import atomic_write_bytes
from lucontrol_env.model.state import IH

_DEG = 180.0 / np.pi


#: The former private name of ``lucontrol_env.figures.pyplot``, still imported by callers.
_pyplot = pyplot


def plot_flights(
    records: Sequence[FlightRecord],
    labels: Sequence[str],
    path: str | Path,
    title: str = "",
    *,
    control_limits: tuple[Sequence[float], Sequence[float]] | None = None,
    scenario: str = "",
) -> Path:
    """Altitude (with reference), altitude error, stabilator, throttle and, when a record's
    Controller II Delta varies, Delta, for one or more flights. Written atomically as PNG.

    Args:
        records: The flights.
        labels: One legend label per flight.
        path: Output file.
        title: Figure title.
        control_limits: ``(lower, upper)`` of ``(stabilator_rad, throttle_deg)``, drawn as dashed
            lines on the control panels.
        scenario: The flight's perturbation / wind / aero scale, written under the title.
    """
    plt = pyplot()

    # A constant Delta (controllers I and III) says nothing a panel would show.
    has_delta = any("delta_s" in r.extras and np.ptp(r.extras["delta_s"]) > 1e-9 for r in records)
    n = 4 + int(has_delta)
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.2 * n), sharex=True)
    ref = records[0]
    axes[0].plot(ref.time_s, ref.reference[:, IH], "k--", lw=1.2, label="reference")
    for r, lab in zip(records, labels, strict=True):
        axes[0].plot(r.time_s, r.state[:, IH], lw=1.0, label=lab)
        axes[1].plot(r.time_s, r.altitude_error_ft, lw=1.0, label=lab)
        axes[2].plot(r.time_s, r.controls[:, 0] * _DEG, lw=1.0, label=lab)
        axes[3].plot(r.time_s, r.controls[:, 1], lw=1.0, label=lab)
        if has_delta and "delta_s" in r.extras:
            axes[4].plot(r.time_s[1:], r.extras["delta_s"], lw=1.0, label=lab)
    axes[0].set_ylabel("altitude, ft")
    axes[1].set_ylabel("h - h_ref, ft")
    axes[2].set_ylabel("stabilator, deg")
    axes[3].set_ylabel("throttle, deg")
    if has_delta:
        axes[4].set_ylabel("Delta, s")
    if control_limits is not None:
        lower, upper = control_limits
        for ax, lo, hi, scale in (
            (axes[2], lower[0], upper[0], _DEG),
            (axes[3], lower[1], upper[1], 1.0),
        ):
            for v in (lo * scale, hi * scale):
                ax.axhline(v, color="tab:red", ls="--", lw=0.9)
        axes[2].text(0.99, 0.02, "dashed: control limits", transform=axes[2].transAxes,
                     ha="right", va="bottom", fontsize=7, color="tab:red")  # fmt: skip
    axes[-1].set_xlabel("time, s")
    axes[0].legend(fontsize=8, loc="best")
    if title or scenario:
        axes[0].set_title("\n".join(t for t in (title, scenario) if t), fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".").lower() or "png", dpi=110)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())
