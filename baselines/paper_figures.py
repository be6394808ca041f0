"""Figures like the paper's Figs. 8-12: altitude and Mach against their references, stabilator."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lucontrol_env.envs.rollout import FlightRecord
from lucontrol_env.figures import pyplot
from lucontrol_env.io import atomic_write_bytes
from lucontrol_env.model.atmosphere import speed_of_sound_fps
from lucontrol_env.model.state import IH, IV

_DEG = 180.0 / np.pi


def mach_history(state: np.ndarray) -> np.ndarray:
    """Mach number V / a(h) along states (K, 6)."""
    return np.array([s[IV] / speed_of_sound_fps(float(s[IH])) for s in state])


def plot_point_to_point(
    records: Sequence[FlightRecord],
    labels: Sequence[str],
    path: str | Path,
    title: str = "",
    altitude_limit_ft: float = 50.0,
    mach_limit: float = 0.01,
) -> Path:
    """Altitude (Figs. 8, 10) and Mach (Figs. 9, 11) with their references and the Challenge error
    bands, and the stabilator (Fig. 12), for one or more flights. Written atomically as PNG."""
    plt = pyplot()

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for r, lab in zip(records, labels, strict=True):
        h_ref = r.reference[:, IH]
        m_ref = mach_history(r.reference)
        line = axes[0].plot(r.time_s, r.state[:, IH], lw=1.0, label=lab)[0]
        axes[0].plot(r.time_s, h_ref, "--", color=line.get_color(), lw=0.8)
        axes[0].fill_between(
            r.time_s, h_ref - altitude_limit_ft, h_ref + altitude_limit_ft,
            color=line.get_color(), alpha=0.12, lw=0,
        )  # fmt: skip
        axes[1].plot(r.time_s, mach_history(r.state), color=line.get_color(), lw=1.0, label=lab)
        axes[1].plot(r.time_s, m_ref, "--", color=line.get_color(), lw=0.8)
        axes[1].fill_between(
            r.time_s, m_ref - mach_limit, m_ref + mach_limit, color=line.get_color(), alpha=0.12,
            lw=0,
        )  # fmt: skip
        axes[2].plot(r.time_s, r.controls[:, 0] * _DEG, color=line.get_color(), lw=1.0, label=lab)
    axes[0].set_ylabel("altitude, ft")
    axes[1].set_ylabel("Mach")
    axes[2].set_ylabel("stabilator, deg")
    axes[2].set_xlabel("time, s")
    axes[0].legend(fontsize=8, loc="best", title="dashed: reference; band: Challenge limit")
    if title:
        axes[0].set_title(title)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())
