"""The environment pages: one per registered id, in Gymnasium's sections.

The prose of each section is the env classes' docstrings (``LuFlightEnv``'s, overridden section by
section by the task class's and, for the incremental ids, by ``IncrementalAction``'s); the tables
come from the code that defines the spaces (``action_entries``, ``observation_entries``,
``state_markdown_table``, ``single_spaces``). ``gen_pages.py`` writes them at build time and
``tests/test_docs.py`` compares them with every id's ``observation_space`` and ``action_space``.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

from lucontrol_env.envs import tasks as task_envs
from lucontrol_env.envs.config import single_spaces
from lucontrol_env.envs.flight_env import LuFlightEnv
from lucontrol_env.envs.wrappers import INCREMENT_GAIN, IncrementalAction
from lucontrol_env.model.airframe import load_airframe
from lucontrol_env.model.state import state_markdown_table
from lucontrol_env.sim.action import ActionMap, action_entries
from lucontrol_env.sim.observation import BLOCK_CONTENTS, OBS_SLICES, observation_entries
from lucontrol_env.tasks.catalog import TASKS, TaskSpec, task_spec
from lucontrol_env.tasks.point_to_point import CHALLENGE_TASKS

#: Gymnasium's sections of an environment page, in its order.
SECTIONS = (
    "Description",
    "Action Space",
    "Observation Space",
    "Rewards",
    "Starting State",
    "Episode End",
    "Arguments",
    "Version History",
)
_HEADING = re.compile(r"^## (.+)$", re.M)
#: The hand-written part of the overview page (how the envs are used), with the generated tables
#: in its ``{{BLOCKS}}`` and ``{{STATE}}`` places.
OVERVIEW = Path(__file__).with_name("envs_overview.md")


def registered_ids() -> list[str]:
    """Every id the package registers: each task's id and its incremental-action variant."""
    return [i for t in TASKS for i in (t.env_id, t.incremental_id)]


def page_path(env_id: str) -> str:
    """The page of ``env_id`` inside the docs."""
    return f"envs/{env_id}.md"


def doc_sections(cls: type) -> dict[str, str]:
    """The ``## Section`` blocks of a class docstring (Markdown, dedented)."""
    doc = inspect.getdoc(cls) or ""
    doc = doc.split("\nArgs:\n", 1)[0]
    parts = _HEADING.split(doc)
    found = {parts[k].strip(): parts[k + 1].strip() for k in range(1, len(parts) - 1, 2)}
    unknown = set(found) - set(SECTIONS)
    if unknown:
        raise ValueError(
            f"{cls.__name__}'s docstring has sections {sorted(unknown)} beyond {SECTIONS}"
        )
    return found


def table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def observation_table() -> str:
    """Every observation entry: index, name, content, unit, scale and the space's bounds."""
    rows = [
        [
            str(e.index),
            f"`{e.name}`",
            e.content,
            e.unit,
            f"{e.scale:g}",
            f"{e.low:g}",
            f"{e.high:g}",
        ]
        for e in observation_entries()
    ]
    head = ["index", "name", "content", "unit", "value = entry x", "low", "high"]
    return table(head, rows)


def action_table(incremental: bool = False) -> str:
    """Every action entry with its bounds and the control it sets (or, for the incremental ids,
    the largest change of that control per step at the default gain)."""
    rows = []
    for e in action_entries(ActionMap.of(load_airframe())):
        span = e.control_high - e.control_low
        last = (
            f"{INCREMENT_GAIN * span / 2:g} {e.unit} per step"
            if incremental
            else f"{e.control_low:g} ... {e.control_high:g} {e.unit}"
        )
        rows.append([str(e.index), e.name, e.content, f"{e.low:g}", f"{e.high:g}", last])
    head = ["index", "name", "control", "low", "high"]
    head.append(
        f"largest change (gain {INCREMENT_GAIN:g})" if incremental else "control at low ... high"
    )
    return table(head, rows)


def _api(cls: type) -> str:
    """An autorefs link to ``cls`` in the API reference."""
    return f"[`{cls.__name__}`][{cls.__module__}.{cls.__qualname__}]"


def _header(env_id: str, cls: type, base: TaskSpec, incremental: bool) -> str:
    obs_space, act_space = single_spaces()
    rows = [
        ["Action Space", f"`{act_space}`"],
        ["Observation Space", f"`{obs_space}`"],
        ["Import", f'`gymnasium.make("{env_id}")`'],
    ]
    if incremental:
        rows.append(["Plain task", f"[`{base.env_id}`]({base.env_id}.md)"])
    else:
        rows.append(
            [
                "Batched",
                f'`gymnasium.make_vec("{env_id}", num_envs=N, vectorization_mode="vector_entry_point")`',
            ]
        )
        rows.append(["Incremental actions", f"[`{base.incremental_id}`]({base.incremental_id}.md)"])
    rows.append(["Class", _api(cls)])
    rows.append(["Controlled by Lu's laws", ", ".join(base.controlled)])
    return table(["property", "value"], rows)


def _challenge_lines(spec: TaskSpec) -> str:
    assert spec.challenge_task is not None
    params = CHALLENGE_TASKS[spec.challenge_task]
    cells = [[f"`{k}`", f"{v:g}"] for k, v in params.items()]
    return f"This id is task {spec.challenge_task}:\n\n" + table(["argument", "value"], cells)


def env_page(env_id: str) -> str:
    """The Markdown page of one registered id."""
    base = task_spec(env_id)
    incremental = env_id != base.env_id
    task_cls = getattr(task_envs, base.env_class)
    sections = doc_sections(LuFlightEnv)
    sections.update(doc_sections(task_cls))
    cls: type = task_cls
    summary = (inspect.getdoc(task_cls) or "").splitlines()[0]
    if incremental:
        wrapper = doc_sections(IncrementalAction)
        plain = f"[`{base.env_id}`]({base.env_id}.md)"
        for name in ("Description", "Arguments"):
            wrapper[name] += f"\n\nThe task, as {plain}:\n\n" + sections[name]
        sections.update(wrapper)
        cls = IncrementalAction
        summary = f"{base.env_id} with incremental actions: {summary}"
    sections["Action Space"] += "\n\n" + action_table(incremental)
    sections["Observation Space"] += (
        "\n\n" + observation_table() + "\n\nThe state variables (the `state`, `reference` and "
        "`error` blocks follow this order; the envelope bounds end a flight as a departure):\n\n"
        + state_markdown_table()
    )
    if base.challenge_task is not None:
        sections["Description"] += "\n\n" + _challenge_lines(base)
    out = [f"# {env_id}", "", summary, "", _header(env_id, cls, base, incremental), ""]
    for name in SECTIONS:
        out += [f"## {name}", "", sections.get(name, "As the plain task."), ""]
    return "\n".join(out)


def blocks_table() -> str:
    """One row per block of the observation: its slice and what it holds."""
    rows = []
    for block, sl in OBS_SLICES.items():
        where = str(sl.start) if sl.stop - sl.start == 1 else f"{sl.start}:{sl.stop}"
        rows.append([where, f"`{block}`", BLOCK_CONTENTS[block]])
    return table(["slice", "block", "content"], rows)


def envs_index() -> str:
    """The overview page: every id, its task and its length."""
    rows = []
    for t in TASKS:
        cls = getattr(task_envs, t.env_class)
        first = (inspect.getdoc(cls) or "").splitlines()[0]
        if t.challenge_task is not None:
            p = CHALLENGE_TASKS[t.challenge_task]
            first = (
                f"Challenge task {t.challenge_task}: from {p['h0_ft']:,.0f} ft, Mach {p['mach0']:g} "
                f"to {p['hf_ft']:,.0f} ft, Mach {p['machf']:g}, {p['duration_s']:g} s"
            )
        rows.append(
            [
                f"[`{t.env_id}`]({t.env_id}.md)",
                first,
                f"[`{t.incremental_id}`]({t.incremental_id}.md)",
            ]
        )
    return "\n".join(
        [
            "# Environments",
            "",
            "Importing `lucontrol_env` registers every id below with Gymnasium, each with its "
            "natively batched vector entry point and an incremental-action variant (the env the "
            "shipped agents were trained on). Every page has Gymnasium's sections; its action and "
            "observation tables are generated from the code that builds the spaces.",
            "",
            table(["id", "task", "incremental-action id"], rows),
            "",
            OVERVIEW.read_text()
            .replace("{{BLOCKS}}", blocks_table())
            .replace("{{STATE}}", state_markdown_table()),
        ]
    )
