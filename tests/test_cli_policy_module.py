"""``--policy module:object`` as a user writes it: the module in the current folder is found
when ``lucontrol`` runs as the installed console script (not only under ``python -m``), and a
``control_dt_s`` attribute that is not an interval is refused in one line naming it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from cli_run import REPO

POLICY_MODULE = """
import numpy as np


class Hold:
    control_dt_s = {dt!r}

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        return np.zeros(obs.shape[:-1] + (2,), dtype=np.float32), state


policy = Hold()
"""
#: What the ``lucontrol`` console script runs (pyproject's [project.scripts] entry).
CONSOLE_SCRIPT = "import sys\nfrom benchmarks.cli.main import main\nsys.exit(main())\n"


def _lucontrol_script(tmp_path: Path, dt: object, *args: str) -> subprocess.CompletedProcess:
    """Run the console script from a user's folder holding ``mypolicy.py``."""
    work, bin_dir = tmp_path / "work", tmp_path / "bin"
    work.mkdir()
    bin_dir.mkdir()
    (work / "mypolicy.py").write_text(POLICY_MODULE.format(dt=dt))
    (bin_dir / "lucontrol").write_text(CONSOLE_SCRIPT)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("LUCONTROL_DEBUG", None)
    return subprocess.run(
        [sys.executable, str(bin_dir / "lucontrol"), *args],
        cwd=work, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip


def test_policy_module_in_the_current_folder_is_imported(tmp_path: Path) -> None:
    p = _lucontrol_script(tmp_path, None, "fly", "LuClimb-v0", "--policy", "mypolicy:policy",
                          "--json")  # fmt: skip
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["policy"] == "mypolicy:policy" and out["control_dt_s"] == 0.02


def test_policy_interval_that_is_not_a_number_is_refused_naming_the_attribute(
    tmp_path: Path,
) -> None:
    p = _lucontrol_script(tmp_path, "fast", "fly", "LuClimb-v0", "--policy", "mypolicy:policy")
    assert p.returncode == 2, p.stderr
    assert "its control_dt_s attribute must be None" in p.stderr
    assert "[0.0001, 1]; got 'fast'" in p.stderr and "could not convert" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
