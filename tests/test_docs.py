"""The documentation site: every registered id has its page with tables that match its spaces, no
docstring uses a Sphinx role, and every tutorial's code runs (short flights and trainings).

The site itself is built by ``mkdocs build --strict`` in CI; these tests read the same page
generators (``docs/gen/``) the build runs.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import gymnasium as gym
import numpy as np
import pytest

import lucontrol_env
from benchmarks.leaderboard.report import readme_section
from lucontrol_env.sim.observation import decode_observation, observation_entries

ROOT = Path(__file__).resolve().parents[1]
GEN = ROOT / "docs" / "gen"


def _load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, GEN / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


envpages = _load("envpages")
api_pages = _load("api_pages")


def _section_table(page: str, section: str) -> list[list[str]]:
    """The rows (cells) of the first table under ``## section`` whose first cell is an index."""
    body = page.split(f"\n## {section}\n", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in body.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0].isdigit():
            rows.append(cells)
        elif rows:
            break
    return rows


def test_every_registered_id_has_a_page() -> None:
    registered = {
        i for i, spec in gym.registry.items() if str(spec.entry_point).startswith("lucontrol_env")
    }
    assert set(lucontrol_env.ENV_IDS) == {i for i in registered if "Incremental" not in i}
    assert set(envpages.registered_ids()) == registered
    nav = (ROOT / "mkdocs.yml").read_text()
    for env_id in registered:
        assert envpages.page_path(env_id) in nav, env_id


@pytest.mark.parametrize("env_id", envpages.registered_ids())
def test_env_page_tables_match_the_spaces(env_id: str) -> None:
    page = envpages.env_page(env_id)
    for section in envpages.SECTIONS:
        assert f"\n## {section}\n" in page
    env = gym.make(env_id)
    try:
        obs, act = env.observation_space, env.action_space
        obs_rows = _section_table(page, "Observation Space")
        assert [int(r[0]) for r in obs_rows] == list(range(obs.shape[0]))
        assert obs.dtype == np.float32 and act.dtype == np.float32
        np.testing.assert_array_equal([float(r[-2]) for r in obs_rows], obs.low)
        np.testing.assert_array_equal([float(r[-1]) for r in obs_rows], obs.high)
        act_rows = _section_table(page, "Action Space")
        assert [int(r[0]) for r in act_rows] == list(range(act.shape[0]))
        np.testing.assert_array_equal([float(r[3]) for r in act_rows], act.low)
        np.testing.assert_array_equal([float(r[4]) for r in act_rows], act.high)
        assert f"`{obs}`" in page and f"`{act}`" in page
    finally:
        env.close()


def test_observation_entries_decode_as_decode_observation() -> None:
    rng = np.random.default_rng(0)
    obs = rng.uniform(-2.0, 2.0, size=len(observation_entries()))
    decoded = decode_observation(obs)
    for e in observation_entries():
        value = np.atleast_1d(getattr(decoded, e.block if e.block != "time" else "time_s"))
        block = [x for x in observation_entries() if x.block == e.block]
        k = e.index - block[0].index
        assert value[k] == pytest.approx(obs[e.index] * e.scale), e.name


def test_every_package_has_an_api_page_in_the_nav() -> None:
    nav = (ROOT / "mkdocs.yml").read_text()
    for path in api_pages.api_pages():
        assert path in nav, path


ROLE = re.compile(r":(?:py:)?(?:class|func|mod|meth|attr|data|exc|obj):`")


def test_no_sphinx_roles_in_the_docstrings() -> None:
    hits = [
        f"{p.relative_to(ROOT)}:{n}"
        for top in api_pages.PACKAGES
        for p in sorted((ROOT / top).rglob("*.py"))
        for n, line in enumerate(p.read_text().splitlines(), 1)
        if ROLE.search(line)
    ]
    assert not hits, f"Sphinx roles render as raw text in the docs; use ``name``: {hits}"


TUTORIALS = sorted((ROOT / "docs" / "tutorials").glob("*.md"))
#: A ``python`` block; one with a ``title="FILE"`` is a file the reader saves, not code to run.
PYTHON_BLOCK = re.compile(r'^```python(?: title="([^"]+)")?\n(.*?)^```', re.M | re.S)


def tutorial_code(page: Path, folder: Path) -> str:
    """The page's ``python`` blocks, in order, as one program; titled blocks saved into ``folder``."""
    code = []
    for title, body in PYTHON_BLOCK.findall(page.read_text()):
        if title:
            (folder / title).write_text(body)
        else:
            code.append(body)
    return "\n".join(code)


@pytest.mark.parametrize("page", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_code_runs(page: Path, tmp_path: Path) -> None:
    """Every ``python`` block of a tutorial, in order, in a fresh interpreter in an empty folder
    (as a reader who copies them runs them)."""
    code = tutorial_code(page, tmp_path)
    assert code.strip(), f"{page.name} has no python block"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    run = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, f"{page.name}:\n{run.stdout[-2000:]}\n{run.stderr[-4000:]}"


def test_readme_is_a_front_page_whose_leaderboard_is_the_committed_one() -> None:
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 250
    result = json.loads((ROOT / "docs" / "leaderboard" / "leaderboard.json").read_text())
    section = readme_section(result)
    ranked = [line for line in section.splitlines() if re.match(r"\| \d+ \| `", line)]
    assert ranked and all(line in readme for line in ranked), "README's ranked table is stale"
    head = section.split("### Headline", 1)[1].split("\n### ", 1)[0]
    rows = [line for line in head.splitlines() if line.startswith("| ") and "suite" not in line]
    assert rows and all(line in readme for line in rows), "README's headline table is stale"
