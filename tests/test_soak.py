"""Long runs: millions of steps with periodic resets, and no growth in memory.

The soak flies every environment in turn (different control intervals, the paper's randomisation,
a wind profile, the actuator models), random actions with some beyond [-1, 1], resets at episode
end and every ``RESET_EVERY`` steps (half of them with explicit options). It runs in a fresh
interpreter with Numba's allocation statistics on, and after a warm-up (every code path compiled
and every buffer allocated) it measures:

* resident memory (RSS) growth,
* live allocations of compiled code (Numba's NRT: allocations minus frees),
* the number of Python objects the garbage collector tracks,

and checks every observation is finite. The default suite runs 200,000 steps; the slow soak
(``pytest -m slow``) runs 10 million.
"""

from __future__ import annotations

import gc
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
RESET_EVERY = 1500


def _rss_kib() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024


def _configs() -> list[tuple[str, dict]]:
    import lucontrol_env
    from lucontrol_env.tasks.climb_data import CLIMB_FILE

    configs = [
        ("LuChallenge1-v0", {"control_dt_s": 0.02, "randomisation": "paper"}),
        ("LuChallenge2-v0", {"control_dt_s": 0.05, "wind": [(0.0, 30.0), (50000.0, -30.0)]}),
        ("LuChallenge3-v0", {"control_dt_s": 0.1, "randomisation": "paper"}),
        (
            "LuPointToPoint-v0",
            {"control_dt_s": 0.02, "stabilator_rate_limit_deg_s": 24.0, "engine_lag_s": 0.5},
        ),
    ]
    if CLIMB_FILE.exists():
        configs.append(("LuClimb-v0", {"control_dt_s": 0.02, "randomisation": "paper"}))
    assert {c[0] for c in configs} | {"LuClimb-v0"} == set(lucontrol_env.ENV_IDS)
    return configs


def soak(n_steps: int, seed: int = 0) -> dict:
    """Fly ``n_steps`` environment steps; return the counts and the memory growth after warm-up."""
    import gymnasium as gym
    import numpy as np
    from numba.core.runtime import rtsys

    envs = [gym.make(env_id, **kwargs).unwrapped for env_id, kwargs in _configs()]
    rng = np.random.default_rng(seed)
    # piecewise-constant random actions (held 1 to 200 steps): some flights crash or depart
    holds = rng.integers(1, 200, size=256)
    block = np.repeat(rng.uniform(-1.2, 1.2, size=(256, 2)), holds, axis=0)[:8192]
    block = np.resize(block, (8192, 2)).astype(np.float32)
    perturbations = [
        {"velocity_fps": float(v), "altitude_ft": float(h)}
        for v, h in zip(rng.uniform(-50, 50, size=64), rng.uniform(0, 50, size=64), strict=True)
    ]  # altitude offsets >= 0: the climb starts 35 ft above the ground
    warm_up = min(max(n_steps // 10, 20_000), 100_000)
    counts = {"steps": 0, "resets": 0, "terminated": 0, "truncated": 0, "nonfinite": 0}
    base: dict[str, int] = {}
    k, e = 0, 0
    env = envs[0]
    env.reset(seed=seed)
    since_reset = 0
    while counts["steps"] < n_steps:
        obs, reward, terminated, truncated, _ = env.step(block[k])
        k = (k + 1) & 8191
        counts["steps"] += 1
        since_reset += 1
        if not (np.isfinite(reward) and np.isfinite(obs).all()):
            counts["nonfinite"] += 1
        if terminated or truncated or since_reset >= RESET_EVERY:
            counts["terminated"] += bool(terminated)
            counts["truncated"] += bool(truncated)
            e += 1
            env = envs[e % len(envs)]
            options = {"perturbation": perturbations[e % 64]} if e % 2 else None
            env.reset(options=options)
            counts["resets"] += 1
            since_reset = 0
        if counts["steps"] == warm_up:
            gc.collect()
            stats = rtsys.get_allocation_stats()
            base = {
                "rss_kib": _rss_kib(),
                "nrt_live": stats.alloc - stats.free,
                "objects": len(gc.get_objects()),
            }
    gc.collect()
    stats = rtsys.get_allocation_stats()
    return {
        **counts,
        "warm_up_steps": warm_up,
        "rss_growth_kib": _rss_kib() - base["rss_kib"],
        "nrt_live_growth": stats.alloc - stats.free - base["nrt_live"],
        "nrt_allocations": stats.alloc,
        "object_growth": len(gc.get_objects()) - base["objects"],
    }


def run_soak(n_steps: int) -> dict:
    """``soak`` in a fresh interpreter with Numba's allocation statistics enabled."""
    env = dict(os.environ, NUMBA_NRT_STATS="1")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    code = (
        f"import json, sys; sys.path.insert(0, {str(REPO / 'tests')!r}); "
        f"from test_soak import soak; print(json.dumps(soak({n_steps})))"
    )
    p = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=REPO,
        timeout=3600,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def _check(result: dict, n_steps: int, rss_budget_kib: int) -> None:
    assert result["steps"] == n_steps
    assert result["nonfinite"] == 0
    assert result["resets"] >= n_steps // RESET_EVERY
    assert result["terminated"] > 0  # random actions do end flights: those paths ran too
    assert result["nrt_allocations"] > 0  # the statistics were on
    assert result["nrt_live_growth"] == 0, result
    assert result["object_growth"] < 200, result
    assert result["rss_growth_kib"] < rss_budget_kib, result


def test_soak_short():
    n = 200_000
    _check(run_soak(n), n, rss_budget_kib=4096)


@pytest.mark.slow
def test_soak_ten_million_steps():
    n = 10_000_000
    _check(run_soak(n), n, rss_budget_kib=8192)
