"""Run ``lucontrol`` as a user would: a fresh process, this checkout on the path, no debug mode."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def run_lucontrol(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    """``python -m benchmarks.cli ARGS`` from the repository root, output captured as text."""
    env = dict(os.environ)
    env.pop("LUCONTROL_DEBUG", None)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return subprocess.run(
        [sys.executable, "-m", "benchmarks.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        cwd=REPO,
    )
