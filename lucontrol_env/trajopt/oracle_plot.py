"""Figure of an oracle flight: altitude and Mach errors of the optimiser and of the env's replay,
and the controls."""

from __future__ import annotations

import io
from typing import Any

import numpy as np

from lucontrol_env.figures import pyplot
from lucontrol_env.io import atomic_write_bytes
from lucontrol_env.trajopt.oracle import OracleSolution


def plot_oracle(
    solution: OracleSolution, replay: dict[str, Any], path: str, title: str = ""
) -> None:
    """Write a PNG: altitude error (optimiser, replay), Mach error, stabilator and throttle."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    t = solution.time_s
    axes[0].plot(t, solution.altitude_error_ft, lw=1.4, label="optimiser")
    axes[0].plot(replay["time_s"], replay["altitude_error_ft"], lw=1.0, ls="--", label="env replay")
    axes[0].axhline(50.0, color="grey", lw=0.6)
    axes[0].axhline(-50.0, color="grey", lw=0.6)
    axes[0].set_ylabel("h - h*, ft")
    axes[0].legend(fontsize=8)
    axes[1].plot(t, solution.mach_error, lw=1.2)
    axes[1].axhline(0.01, color="grey", lw=0.6)
    axes[1].axhline(-0.01, color="grey", lw=0.6)
    axes[1].set_ylabel("M - M* (optimiser)")
    axes[2].plot(t, np.degrees(solution.controls[:, 0]), lw=1.2, label="stabilator, deg")
    ax2 = axes[2].twinx()
    ax2.plot(t, solution.controls[:, 1], lw=1.0, color="tab:orange", label="throttle, deg")
    axes[2].set_ylabel("stabilator, deg")
    ax2.set_ylabel("throttle, deg")
    for ax in axes:
        ax.set_xlabel("time, s")
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
