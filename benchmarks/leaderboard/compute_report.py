"""The leaderboard's compute section: each entry's time per control step (mean and 99th
percentile), as Markdown lines."""

from __future__ import annotations

from typing import Any


def compute_lines(result: dict[str, Any]) -> list[str]:
    """Each entry's compute time per control step (wall clock of this run, not a ranked number)."""
    compute = result.get("compute") or {}
    if not compute:
        return []
    lines = [
        "",
        "### Compute per control step",
        "",
        "Time in the entry's `predict` per control step of one flight, over every flight of this "
        "run (a batched call over N flights counts N steps; wall clock on this machine, so it "
        "varies from run to run and is not part of the ranking). The 99th percentile is over "
        "single control steps where the policy times each flight's step itself (`nmpc`), else "
        "over its `predict` calls, each divided by the flights it computed.",
        "",
        "| entry | dt, s | ms per control step | 99th percentile, ms | real-time factor | control steps |",
        "|---|---|---|---|---|---|",
    ]
    dts = {e["name"]: e["control_dt_s"] for e in result["entries"]}
    for name in result["ranking"]["overall"]:
        c = compute.get(name)
        if c is None:
            continue
        dt = dts.get(name)
        ms = c["policy_ms_per_step"]
        factor = f"{1e3 * dt / ms:,.0f}" if dt and ms > 0 else "-"
        dt_text = f"{dt:g}" if dt else "-"
        p99 = c.get("policy_ms_p99")
        p99_text = f"{p99:.3g}" if p99 is not None else "-"
        lines.append(
            f"| `{name}` | {dt_text} | {ms:.3g} | {p99_text} | {factor} | {c['control_steps']:,} |"
        )
    return lines
