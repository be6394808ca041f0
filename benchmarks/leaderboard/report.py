"""The leaderboard's outputs: LEADERBOARD.md, leaderboard.json and the figures."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.leaderboard.compute_report import compute_lines
from benchmarks.leaderboard.config import SUITE_TITLES
from benchmarks.leaderboard.oracle_scores import oracle_lines
from benchmarks.leaderboard.overall_score import headline_lines, score_lines
from benchmarks.leaderboard.seed_stats import performance_profile_figure, seed_statistics
from lucontrol_env.io import atomic_write_bytes, atomic_write_text, to_jsonable

FIGURE_SUITES = ("table1", "table2", "robustness", "challenge")
N_LEADING = 4


def public(result: dict[str, Any]) -> dict[str, Any]:
    """The JSON-ready result (without the flight histories)."""
    return to_jsonable({k: v for k, v in result.items() if not k.startswith("_")})


def _num(x: float) -> str:
    if x is None:
        return "-"
    if abs(x) >= 100:
        return f"{x:,.0f}"
    if abs(x) >= 10:
        return f"{x:.1f}"
    return f"{x:.2f}"


def _cell(s: dict[str, Any], suite_name: str) -> str:
    if s["status"] != "ok":
        return "n/a"
    if suite_name == "monte_carlo":
        text = (
            f"{_num(s['E_bar_ft'])} / {_num(s['E_bar_p95_ft'])} / {_num(s['E_bar_worst_ft'])}"
            f" / {100 * s['crash_rate']:.0f} %"
        )
        return text
    text = f"{_num(s['E_max_ft'])} / {_num(s['E_bar_ft'])}"
    if s["n_failed"]:
        text += f" **({s['n_failed']} of {s['n_cases']} failed)**"
    if suite_name == "challenge":
        text += f" [{s['n_within_limits']}/{s['n_cases']} in limits]"
    return text


def markdown(result: dict[str, Any]) -> str:
    """The ranked leaderboard as Markdown."""
    cfg = result["config"]
    suites = cfg["suites"]
    by_name = {e["name"]: e for e in result["entries"]}
    lines = [
        "# LuControl leaderboard",
        "",
        f"Every entry flies the same cases; Monte-Carlo: the first {cfg['mc_n']} flights of "
        f"the Monte-Carlo study with seed {cfg['seed']} (lucontrol montecarlo's flights)"
        + (f"; only the first {cfg['max_cases']} cases of each suite" if cfg["max_cases"] else "")
        + ". Cells are E_max / E_bar in ft (Eq. 23, per suite: the worst flight's E_max and the "
        "mean E_bar); Monte-Carlo cells are E_bar mean / 95th percentile / worst / crash rate. "
        "Within each suite an entry with fewer crashed or departed flights ranks above one with "
        "more, whatever the errors (a failed flight ranks below every finished one), then lower "
        "mean E_bar; the overall rank is by the overall score (next section: errors as ratios "
        "to the oracle's, Mach counted, failures counted).",
        "",
        "| rank | entry | kind | dt, s | " + " | ".join(SUITE_TITLES[s] for s in suites) + " |",
        "|---" * (4 + len(suites)) + "|",
    ]
    notes: dict[str, list[str]] = {}  # the reason (the entry's name taken out) -> its entries
    for i, name in enumerate(result["ranking"]["overall"], 1):
        e = by_name[name]
        dt = f"{e['control_dt_s']:g}" if e["control_dt_s"] else "-"
        cells = []
        for s in suites:
            cell = _cell(e["suites"][s], s)
            if cell == "n/a":
                reason = str(e["suites"][s]["reason"]).replace(name, "the entry")
                named = notes.setdefault(reason, [])
                if f"`{name}`" not in named:
                    named.append(f"`{name}`")
                cell = f"n/a[^{list(notes).index(reason) + 1}]"
            cells.append(cell)
        kind = e["kind"] + (" (preview)" if e.get("privileged") else "")
        kind += " (warm start)" if e.get("warm_start") else ""
        lines.append(f"| {i} | `{name}` | {kind} | {dt} | " + " | ".join(cells) + " |")
    privileged = [
        f"`{e['name']}` {e['privileged']}" for e in result["entries"] if e.get("privileged")
    ]
    if privileged:
        lines += ["", "(preview): " + "; ".join(privileged) + "."]
    warm = [
        f"`{e['name']}` ({', '.join(f'{k}: {v}' for k, v in sorted(e['warm_start'].items()))})"
        for e in result["entries"]
        if e.get("warm_start")
    ]
    if warm:
        lines += [
            "",
            "(warm start): the agent (PPO or SAC, as its name says) started from a clone of a "
            "scripted entry's flights, which read "
            "only the observation (`warm_start` in the recipe): " + "; ".join(warm) + ".",
        ]
    if notes:
        lines += ["", "n/a (the entry cannot fly the suite; one note per reason):", ""]
        lines += [
            f"[^{k}]: {reason} ({', '.join(named)})"
            for k, (reason, named) in enumerate(notes.items(), 1)
        ]
    lines += score_lines(result, SUITE_TITLES) + headline_lines(result, SUITE_TITLES)
    lines += _headline_lines(result) + _iqm_lines(result) + _seed_lines(result)
    lines += oracle_lines(result)
    lines += compute_lines(result)
    for s in suites:
        lines += _suite_lines(result, s)
    return "\n".join(lines) + "\n"


def _headline_lines(result: dict[str, Any]) -> list[str]:
    h = result.get("headline") or {}
    if not h:
        return []
    lines = [
        "",
        f"## Headline: `{h['learned']}` against `{h['reference']}`",
        "",
        f"E_bar ratio = E_bar(`{h['learned']}`) / E_bar(`{h['reference']}`), mean over the suite's "
        "flights; below 1 the learned agent tracks better.",
        "",
        "| suite | learned E_bar, ft | reference E_bar, ft | ratio | failed (learned / reference) |"
        + (" group mean E_bar, ft | group ratio | group failed |" if h.get("group") else ""),
        "|---|---|---|---|---|" + ("---|---|---|" if h.get("group") else ""),
    ]
    if h.get("group"):
        members = ", ".join(f"`{m}`" for m in h["group_members"])
        lines.insert(5, f"Group `{h['group']}` ({members}): the same ratio for the mean E_bar over "
                     "its seeds.\n")  # fmt: skip
    for s, row in h["suites"].items():
        if row is None:
            lines.append(
                f"| {SUITE_TITLES[s]} | n/a | n/a | n/a | |" + (" | | |" if h.get("group") else "")
            )
            continue
        ratio = f"{row['ratio']:.2f}" if row["ratio"] is not None else "-"
        line = (
            f"| {SUITE_TITLES[s]} | {_num(row['learned_E_bar_ft'])} | "
            f"{_num(row['reference_E_bar_ft'])} | {ratio} | "
            f"{row['learned_failed']} / {row['reference_failed']} |"
        )
        if h.get("group"):
            g = row.get("group_mean_ratio")
            line += (
                f" {_num(row.get('group_mean_E_bar_ft'))} | {f'{g:.2f}' if g else '-'} | "
                f"{row.get('group_failed', '-')} |"
            )
        lines.append(line)
    return lines


def _iqm_lines(result: dict[str, Any]) -> list[str]:
    """The rliable section: IQM [95 % interval] of the crash-penalised E_bar per algorithm."""
    stats = result.get("seed_stats")
    if not stats:
        return []
    suites = result["config"]["suites"]
    lines = [
        "",
        "## Seeds with rliable: IQM [95 % stratified-bootstrap interval] of E_bar* (ft)",
        "",
        "E_bar* charges a crashed or departed flight its E_max for the rest of the reference, "
        "(E_bar t_f + E_max (T - t_f)) / T, so a crash never scores better than holding its worst "
        "error to the end. Runs: the seeds of a group (one run for any other entry); tasks: the "
        f"suite's flights; {stats['bootstrap_reps']} bootstrap resamples "
        "(`benchmarks/leaderboard/seed_stats.py`).",
        "",
        "| algorithm | runs | " + " | ".join(SUITE_TITLES[s] for s in suites) + " |",
        "|---" * (2 + len(suites)) + "|",
    ]
    for algo, names in stats["runs"].items():
        cells = []
        for s in suites:
            r = stats["suites"].get(s, {}).get(algo)
            cells.append(
                "n/a" if r is None else
                f"{_num(r['iqm_ft'])} [{_num(r['ci_low_ft'])}, {_num(r['ci_high_ft'])}]"
            )  # fmt: skip
        lines.append(f"| `{algo}` | {len(names)} | " + " | ".join(cells) + " |")
    return lines


def _seed_lines(result: dict[str, Any]) -> list[str]:
    groups = result.get("seed_groups") or {}
    if not groups:
        return []
    lines = ["", "## Seeds: mean +- sample std of E_bar (ft), [min, max]", ""]
    suites = result["config"]["suites"]
    lines.append("| group | seeds | " + " | ".join(SUITE_TITLES[s] for s in suites) + " |")
    lines.append("|---" * (2 + len(suites)) + "|")
    for g, info in groups.items():
        cells = []
        for s in suites:
            r = info["suites"][s]
            if r is None:
                cells.append("n/a")
                continue
            cell = (
                f"{_num(r['E_bar_mean_ft'])} +- {_num(r['E_bar_std_ft'])} "
                f"[{_num(r['E_bar_min_ft'])}, {_num(r['E_bar_max_ft'])}]"
            )
            if r["n_failed_total"]:
                cell += f" ({r['n_failed_total']} failed)"
            cells.append(cell)
        lines.append(f"| `{g}` | {len(info['members'])} | " + " | ".join(cells) + " |")
    return lines


def _suite_lines(result: dict[str, Any], s: str) -> list[str]:
    by_name = {e["name"]: e for e in result["entries"]}
    ranked = result["ranking"][s]
    if not ranked:
        return []
    lines = ["", f"## {SUITE_TITLES[s]}", ""]
    if s == "monte_carlo":
        lines += [
            "| rank | entry | E_bar mean | E_bar p95 | E_bar worst | E_max mean | crash rate |",
            "|---|---|---|---|---|---|---|",
        ]
        for i, name in enumerate(ranked, 1):
            r = by_name[name]["suites"][s]
            lines.append(
                f"| {i} | `{name}` | {_num(r['E_bar_ft'])} | {_num(r['E_bar_p95_ft'])} | "
                f"{_num(r['E_bar_worst_ft'])} | {_num(r['E_max_mean_ft'])} | "
                f"{100 * r['crash_rate']:.0f} % |"
            )
        return lines
    cases = [c["case"] for c in by_name[ranked[0]]["suites"][s]["cases"]]
    lines.append("| rank | entry | " + " | ".join(cases) + " |")
    lines.append("|---" * (2 + len(cases)) + "|")
    for i, name in enumerate(ranked, 1):
        cells = []
        for c in by_name[name]["suites"][s]["cases"]:
            cell = f"{_num(c['E_max_ft'])} / {_num(c['E_bar_ft'])}"
            if c["outcome"] != "finished":
                cell += f" **{c['outcome'].split(':')[0]} at {c['time_flown_s']:.1f} s**"
            cells.append(cell)
        lines.append(f"| {i} | `{name}` | " + " | ".join(cells) + " |")
    return lines


HOW_TO_ADD = """### Add your own policy

Any object with Stable-Baselines3's `predict(observation, state=None, episode_start=None,
deterministic=True) -> (action, state)` can enter. It receives the env's raw 40-entry observation
(state, reference and its derivatives, tracking error, mask, previous action, time; see
`lucontrol_env.sim.observation`), one row per flight when the leaderboard flies a batch (shape
`(N, 40)`; a policy that only takes `(40,)` is flown one flight at a time), and returns actions in
`[-1, 1]^2` (stabilator, throttle). Give it a `control_dt_s` attribute to fly at another control
interval than the default 0.02 s.

```bash
lucontrol leaderboard --policy mypackage.mymodule:my_policy     # an object, or a zero-argument factory
lucontrol leaderboard --policy runs/<run>/model.zip             # a model saved by `lucontrol train`
lucontrol leaderboard --no-defaults --policy lu3 --policy mypackage.mymodule:my_policy --mc-n 20
```

A `.zip` saved by `lucontrol train` finds its `model_vecnormalize.pkl` and `model.json` beside
it (observation statistics, control interval, action map). A model flies only with that metadata,
checked: a zip from elsewhere needs a `NAME.json` beside it with at least `control_dt_s` and
`action_transform` (`null` for absolute actions), and an agent whose `tables_sha256` or
`lucontrol_version` names another model flies with a one-line warning naming both. Train one with
`lucontrol train --algo ppo --env LuClimb-v0 --timesteps 1000000 --seed 0`; the hyperparameters
are RL Zoo files (`baselines/rl/hyperparams/`), so
`python -m rl_zoo3.train --algo sac --env LuClimb-v0 --gym-packages lucontrol_env --conf-file
baselines/rl/hyperparams/sac.yml` works as well.
"""


def readme_section(result: dict[str, Any]) -> str:
    """The README's leaderboard section: the ranked table, the rliable seed statistics, the
    oracle's ratios, the headline ratios, how to enter."""
    body = markdown(result)
    table = body.split("\n## ")[0].split("\n", 2)[2]
    parts = [
        "## Leaderboard",
        "",
        "`lucontrol leaderboard` (default run) gives:",
        "",
        table.strip(),
    ]
    # The field's standard first (IQM and stratified-bootstrap intervals over seeds), then the
    # oracle's bounds and ratios, then the best learned entry and the plain seed spread.
    iqm = _iqm_lines(result)
    if iqm:
        parts += ["", "#" + "\n".join(iqm).strip()]
    oracle = oracle_lines(result)
    if oracle:
        parts += ["", "\n".join("#" + x if x.startswith("#") else x for x in oracle).strip()]
    score = score_lines(result, SUITE_TITLES)
    if score:
        parts += ["", "#" + "\n".join(score).strip()]
    head = headline_lines(result, SUITE_TITLES) or _headline_lines(result)
    if head:
        parts += ["", "#" + "\n".join(head).strip()]
    seeds = _seed_lines(result)
    if seeds:
        parts += ["", "#" + "\n".join(seeds).strip()]
    parts += ["", "#" + HOW_TO_ADD.strip()]
    return "\n".join(parts) + "\n"


# ---------------------------------------------------------------------------------------- figures
def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    _pyplot().close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def bar_chart(result: dict[str, Any], s: str, path: Path) -> Path | None:
    """Per algorithm on one suite: the IQM of the crash-penalised E_bar with its 95 % interval
    (``benchmarks.leaderboard.seed_stats``; log scale, ranked as the leaderboard ranks, entries with failed
    flights in red and hatched); without rliable, the mean E_bar per entry."""
    stats = (result.get("seed_stats") or {}).get("suites", {}).get(s)
    if stats:
        return _iqm_bar_chart(result, s, stats, path)
    by_name = {e["name"]: e for e in result["entries"]}
    ranked = result["ranking"][s]
    if not ranked:
        return None
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(max(5.0, 0.7 * len(ranked) + 2), 3.6))
    vals = [max(by_name[n]["suites"][s]["E_bar_ft"], 1e-3) for n in ranked]
    failed = [by_name[n]["suites"][s]["n_failed"] > 0 for n in ranked]
    colors = ["tab:red" if f else "tab:blue" for f in failed]
    bottom = 10.0 ** np.floor(np.log10(min(vals)))
    ax.bar(range(len(ranked)), np.array(vals) - bottom, bottom=bottom, color=colors)
    for i, n in enumerate(ranked):
        label = _num(vals[i])
        if failed[i]:
            label += f"\n{by_name[n]['suites'][s]['n_failed']} failed"
        ax.text(i, vals[i], label, ha="center", va="bottom", fontsize=7,
                color="tab:red" if failed[i] else "black")  # fmt: skip
    ax.set_xticks(range(len(ranked)), ranked, rotation=30, ha="right", fontsize=8)
    ax.set_yscale("log")
    ax.set_ylim(bottom, max(vals) * 3.0)
    ax.set_ylabel("mean E_bar, ft")
    ax.set_title(f"{SUITE_TITLES[s]} (ranked; red: crash or departure)", fontsize=9)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return _save(fig, path)


def _iqm_bar_chart(
    result: dict[str, Any], s: str, stats: dict[str, dict[str, float]], path: Path
) -> Path | None:
    runs = result["seed_stats"]["runs"]
    by_name = {e["name"]: e for e in result["entries"]}
    order = {n: i for i, n in enumerate(result["ranking"][s])}
    algos = sorted(stats, key=lambda a: min(order.get(n, len(order)) for n in runs[a]))
    if not algos:
        return None
    failed = [sum(by_name[n]["suites"][s]["n_failed"] for n in runs[a]) for a in algos]
    iqm = np.array([max(stats[a]["iqm_ft"], 1e-3) for a in algos])
    lo = np.array([max(stats[a]["ci_low_ft"], 1e-3) for a in algos])
    hi = np.array([max(stats[a]["ci_high_ft"], 1e-3) for a in algos])
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(max(7.0, 0.75 * len(algos) + 2.5), 5.0))
    bottom = 10.0 ** np.floor(np.log10(min(lo.min(), iqm.min())))
    x = np.arange(len(algos))
    bars = ax.bar(x, iqm - bottom, bottom=bottom,
                  color=["tab:red" if f else "tab:blue" for f in failed])  # fmt: skip
    for bar, f in zip(bars, failed, strict=True):
        if f:
            bar.set_hatch("//")
    ax.errorbar(x, iqm, yerr=[iqm - lo, hi - iqm], fmt="none", ecolor="black", capsize=4, lw=1.2)
    for i, a in enumerate(algos):
        label = _num(stats[a]["iqm_ft"])
        if failed[i]:
            label += f"\n{failed[i]} failed"
        ax.text(i, hi[i] * 1.15, label, ha="center", va="bottom", fontsize=10,
                color="tab:red" if failed[i] else "black")  # fmt: skip
    names = [f"{a} (x{stats[a]['runs']})" if stats[a]["runs"] > 1 else a for a in algos]
    ax.set_xticks(x, names, rotation=35, ha="right", fontsize=11)
    ax.set_yscale("log")
    ax.set_ylim(bottom, hi.max() * 6.0)
    ax.tick_params(axis="y", labelsize=11)
    ax.set_ylabel("IQM of E_bar*, ft (95 % CI)", fontsize=12)
    ax.set_title(f"{SUITE_TITLES[s]}: ranked; red/hatched: crash or departure", fontsize=12)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return _save(fig, path)


def profile_chart(result: dict[str, Any], s: str, path: Path) -> Path | None:
    """Performance profiles (fraction of flights with E_bar* <= tau) of the leading algorithms."""
    stats = (result.get("seed_stats") or {}).get("suites", {}).get(s)
    if not stats:
        return None
    leading = sorted(stats, key=lambda a: stats[a]["iqm_ft"])[: 2 * N_LEADING]
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    if not performance_profile_figure(result, s, leading, ax):
        plt.close(fig)
        return None
    ax.set_xlabel("tau: E_bar*, ft", fontsize=12)
    ax.set_ylabel("fraction of flights with E_bar* <= tau", fontsize=12)
    ax.set_title(f"{SUITE_TITLES[s]}: performance profiles (95 % CI)", fontsize=12)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9, loc="lower right")
    fig.tight_layout()
    return _save(fig, path)


def error_histories(result: dict[str, Any], s: str, path: Path) -> Path | None:
    """h - h_ref over time for the leading entries of a suite, one panel per case."""
    flights = result.get("_flights") or {}
    ranked = result["ranking"].get(s, [])
    leaders = ranked[:N_LEADING]
    ref = result["config"]["reference_entry"]
    if ref in ranked and ref not in leaders:
        leaders.append(ref)
    if not leaders:
        return None
    cases = [r.case for r in flights[leaders[0]][s]]
    plt = _pyplot()
    ncol = min(3, len(cases))
    nrow = int(np.ceil(len(cases) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 2.6 * nrow), squeeze=False)
    for k, case in enumerate(cases):
        ax = axes[k // ncol][k % ncol]
        for name in leaders:
            r = flights[name][s][k]
            ax.plot(r.time_s, r.altitude_error_ft, lw=1.0, label=name)
            if r.failed:
                ax.plot(r.time_s[-1], r.altitude_error_ft[-1], "rx")
        ax.set_title(case, fontsize=9)
        ax.set_yscale("symlog", linthresh=10.0)
        ax.grid(alpha=0.3)
        ax.set_xlabel("time, s", fontsize=8)
        ax.set_ylabel("h - h_ref, ft", fontsize=8)
    for k in range(len(cases), nrow * ncol):
        axes[k // ncol][k % ncol].axis("off")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{SUITE_TITLES[s]}: altitude error of the leading entries", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def write_outputs(result: dict[str, Any], out_dir: str | Path, figures: bool = True) -> list[Path]:
    """Write LEADERBOARD.md, leaderboard.json and (optionally) the figures into ``out_dir``."""
    out = Path(out_dir)
    if "seed_stats" not in result:
        result["seed_stats"] = seed_statistics(result)
    written = [
        atomic_write_text(out / "LEADERBOARD.md", markdown(result)),
        atomic_write_text(out / "leaderboard.json", json.dumps(public(result), indent=2)),
        atomic_write_text(out / "README_SECTION.md", readme_section(result)),
    ]
    if figures:
        try:
            _pyplot()
        except ImportError:
            return written
        for s in result["config"]["suites"]:
            p = bar_chart(result, s, out / f"bar_{s}.png")
            if p:
                written.append(p)
            p = profile_chart(result, s, out / f"profile_{s}.png")
            if p:
                written.append(p)
            if s in FIGURE_SUITES:
                p = error_histories(result, s, out / f"altitude_error_{s}.png")
                if p:
                    written.append(p)
    return written
