"""Labels and table cells shared by the reproduction report and its Markdown."""

from __future__ import annotations

from typing import Any

POLICY_LABEL = {"lu1": "I", "lu2": "II", "lu3": "III", "lu3-qp": "III-QP", "open-loop": "open loop"}
#: Below this E_max (ft) a flight counts as tracking from (near) zero error in the halving table.
NEAR_ZERO_FT = 10.0


def fmt_flight(r: dict | None) -> str:
    """``"E_max / E_bar"`` of one flight's result, with its crash or departure."""
    if r is None:
        return "-"
    if "error" in r:
        return "error"
    m = r["metrics"]
    s = f"{m['E_max_ft']:.4g} / {m['E_bar_ft']:.4g}"
    if m["crashed"]:
        s += f" (crash {m['time_flown_s']:.1f} s)"
    elif m["departed"]:
        s += f" (departed {m['time_flown_s']:.1f} s)"
    return s


def fmt_paper(pair: Any) -> str:
    """The paper's ``(E_max, E_bar)`` pair as the tables show it."""
    if pair is None:
        return "-"
    if isinstance(pair, str):
        return pair
    return f"{pair[0]:g} / {pair[1]:g}"


def per_controller_text(by_controller: dict[str, tuple[int, int]]) -> str:
    """``"I 18 of 18, II 10 of 18, ..."`` from the halving check's per-controller counts."""
    return ", ".join(f"{POLICY_LABEL[p]} {a} of {n}" for p, (a, n) in by_controller.items())
