"""A batched Monte-Carlo robustness study: N climbs of one controller in one vector env.

All N aircraft fly at once in ``LuVectorEnv``
(``benchmarks.flying.fly_batch``), each from its own random
start drawn by the env's domain randomisation over the paper's ranges
(``lucontrol_env.tasks.scenarios.PAPER_RANDOMISATION``: V +-80 ft/s, alpha and theta +-5 deg,
q +-8 deg/s, h 0..1000 ft, the paper's wind with probability 1/2, aero scale 0.7-1.3), and the
controller computes all N controls in one ``predict`` call per step, at its own control interval
(Lu's controllers at the env's 0.02 s, the NMPC at its 0.1 s, as on the leaderboard). Each aircraft's first episode
is kept (an aircraft that ends early is autoreset and flies on uncounted, so every step still
moves all N)::

    lucontrol montecarlo [--n 10000] [--policy lu3] [--seed 0] [--out DIR] [--json]

The study seed gives every flight its own stream: flight i is reset with the seed of child i of
``numpy.random.SeedSequence(seed)`` (``lucontrol_env.tasks.scenarios.study_flight_seeds``),
so studies with seeds k and k + 1 share no flight, and flight i is the same in a study of any
size (a shard of flights ``[a, a + m)`` flies exactly those flights). The leaderboard's
``monte_carlo`` suite is the same study's first flights (``lucontrol_env.tasks.suites.monte_carlo``).

Reported: wall time, flights and aircraft-steps per second, the E_bar distribution (mean, 95th
percentile, worst over finished flights) and the failure rate (crash or envelope departure).
"""

from __future__ import annotations

import math
from functools import partial
from typing import Any

import numpy as np
from tqdm import tqdm

from baselines.lu import make_controller
from baselines.nmpc import make_nmpc
from benchmarks.flying import fly_batch, policy_control_dt_s
from lucontrol_env.envs.config import DEFAULT_CONTROL_DT_S
from lucontrol_env.envs.vector_env import make_vector_env
from lucontrol_env.io import atomic_write_bytes
from lucontrol_env.model.provenance import model_stamp
from lucontrol_env.tasks.scenarios import study_flight_seeds

#: How a study seed becomes the flights' reset seeds (recorded with every result).
SEEDING = "flight i: SeedSequence(seed).spawn(n)[i].generate_state(1, uint64)[0]"
#: Batched policies this study accepts (their ``predict`` takes an (N, 40) observation batch):
#: the Lu controllers and the NMPC (which solves its rows one after the other, about 3 ms each).
POLICIES = ("lu1", "lu2", "lu3", "lu3-qp", "nmpc")


def batched_monte_carlo(
    n: int = 10_000,
    policy: str = "lu3",
    seed: int = 0,
    env_id: str = "LuClimb-v0",
    progress: bool = False,
    per_flight: bool = False,
    first: int = 0,
) -> dict[str, Any]:
    """Fly ``n`` randomised flights of ``policy`` at once; statistics of their first episodes.

    The flights are flights ``first .. first + n - 1`` of the study with ``seed`` (see the module
    docstring). With ``per_flight`` the result also holds ``flights``: each flight's reset seed,
    E_bar and E_max (ft) and whether it failed, in flight order.

    Raises:
        ValueError: if ``n`` is not a positive integer, ``policy`` is not one of ``POLICIES``, or
            ``seed`` or ``first`` is not a non-negative integer.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer; got {n!r}")
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {', '.join(POLICIES)}; got {policy!r}")
    seeds = study_flight_seeds(seed, int(n), first)  # also checks seed and first
    # Each policy flies at its own control interval, as on the leaderboard (policy_control_dt_s).
    build = make_nmpc if policy == "nmpc" else partial(make_controller, policy)
    venv = make_vector_env(int(n), env_id=env_id, randomisation="paper")
    controller = build(env_id, venv)
    dt_s = policy_control_dt_s(controller)
    if not math.isclose(dt_s, venv.control_dt_s):
        venv = make_vector_env(int(n), env_id=env_id, randomisation="paper", control_dt_s=dt_s)
        controller = build(env_id, venv)
    bar = tqdm(total=n, desc=f"monte carlo {policy}", unit="flight") if progress else None
    flights = fly_batch(
        controller, venv, seeds, episode_start=False,
        predict_kwargs={"deterministic": True}, on_end=bar.update if bar is not None else None,
    )  # fmt: skip
    if bar is not None:
        bar.close()
    e_bar = np.array([m["E_bar_ft"] for m in flights.metrics], dtype=float)
    e_max = np.array([m["E_max_ft"] for m in flights.metrics], dtype=float)
    failed = np.array([bool(m["crashed"] or m["departed"]) for m in flights.metrics])
    wall_s, steps = flights.fly_s, flights.vector_steps
    out: dict[str, Any] = {
        "policy": policy,
        "env_id": env_id,
        "control_dt_s": float(venv.control_dt_s),
        "n_flights": int(n),
        "seed": int(seed),
        "seeding": SEEDING,
        "steps": steps,
        "wall_time_s": wall_s,
        "flights_per_s": n / wall_s,
        "aircraft_steps_per_s": n * steps / wall_s,
        **flight_statistics(e_bar, e_max, failed),
        "model": model_stamp(),
    }
    if per_flight:
        out["flights"] = {
            "seed": seeds,
            "E_bar_ft": e_bar.tolist(),
            "E_max_ft": e_max.tolist(),
            "failed": failed.tolist(),
        }
    return out


def flight_statistics(e_bar: np.ndarray, e_max: np.ndarray, failed: np.ndarray) -> dict[str, Any]:
    """The study's statistics of N flights (arrays in flight order; ``None`` if all failed).

    Over the finished flights F (not crashed, not departed): mean, 95th percentile (linear
    interpolation) and maximum of E_bar, maximum of E_max; over all N: failure rate |failed| / N.
    """
    ok = ~np.asarray(failed, dtype=bool)
    e_bar, e_max = np.asarray(e_bar, dtype=float), np.asarray(e_max, dtype=float)
    return {
        "E_bar_mean_ft": float(np.mean(e_bar[ok])) if ok.any() else None,
        "E_bar_p95_ft": float(np.percentile(e_bar[ok], 95)) if ok.any() else None,
        "E_bar_worst_ft": float(np.max(e_bar[ok])) if ok.any() else None,
        "E_max_worst_ft": float(np.max(e_max[ok])) if ok.any() else None,
        "failure_rate": float((~ok).mean()),
    }


def plot_monte_carlo(result: dict[str, Any], path: str) -> None:
    """Histogram of the finished flights' E_bar (log bins), failures counted in the title.

    Needs ``result`` from ``batched_monte_carlo`` with ``per_flight=True``; written atomically.
    """
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = result["flights"]
    e_bar = np.asarray(f["E_bar_ft"], dtype=float)[~np.asarray(f["failed"], dtype=bool)]
    fig, ax = plt.subplots(figsize=(7, 4))
    if e_bar.size:
        lo, hi = max(e_bar.min(), 1e-3), max(e_bar.max(), 1e-2)
        ax.hist(e_bar, bins=np.geomspace(lo, hi * 1.001, 40).tolist(), color="tab:blue")
        ax.set_xscale("log")
        for q, style in ((50, "--"), (95, ":")):
            v = np.percentile(e_bar, q)
            ax.axvline(v, color="k", ls=style, lw=1, label=f"{q}th percentile {v:,.0f} ft")
        ax.legend()
    ax.set_xlabel("E_bar, ft (finished flights)")
    ax.set_ylabel("flights")
    ax.set_title(
        f"{result['policy']} on {result['env_id']}: {result['n_flights']:,} randomised flights, "
        f"{100 * result['failure_rate']:.1f} % failed"
    )
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def summary_line(result: dict[str, Any]) -> str:
    """One line of a ``batched_monte_carlo`` result for people (n/a if every flight failed)."""

    def ft(key: str) -> str:
        return "n/a" if result[key] is None else f"{result[key]:,.0f} ft"

    return (
        f"{result['n_flights']:,} {result['policy']} flights of {result.get('env_id', '?')} "
        f"at {result.get('control_dt_s', DEFAULT_CONTROL_DT_S):g} s (paper randomisation, seed "
        f"{result.get('seed', '?')}) in {result['wall_time_s']:.1f} s "
        f"({result['aircraft_steps_per_s']:,.0f} aircraft-steps/s, env and controller): E_bar mean "
        f"{ft('E_bar_mean_ft')}, 95th percentile {ft('E_bar_p95_ft')}, worst "
        f"{ft('E_bar_worst_ft')}; {100 * result['failure_rate']:.1f} % crashed or departed"
    )
