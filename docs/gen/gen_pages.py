"""Pages generated at build time (mkdocs-gen-files): the environment pages, the leaderboard
rendered from its JSON and the API reference from the docstrings.

Every generated page must be in ``mkdocs.yml``'s nav: a page the nav does not list fails the build.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import mkdocs_gen_files

sys.path.insert(0, str(Path(__file__).resolve().parent))

import api_pages  # noqa: E402
import envpages  # noqa: E402

from benchmarks.leaderboard.report import markdown as leaderboard_markdown  # noqa: E402

DOCS = Path(__file__).resolve().parents[1]


def _nav_paths(items: object) -> set[str]:
    """Every page path of a nav (nested lists and dicts of ``title: path``)."""
    found: set[str] = set()
    if isinstance(items, str):
        found.add(items)
    elif isinstance(items, list):
        for item in items:
            found |= _nav_paths(item)
    elif isinstance(items, dict):
        for value in items.values():
            found |= _nav_paths(value)
    return found


def leaderboard_page() -> str:
    """The leaderboard as ``lucontrol leaderboard`` writes it, from the committed JSON, with its figures."""
    result = json.loads((DOCS / "leaderboard" / "leaderboard.json").read_text())
    text = leaderboard_markdown(result)
    figures = ["", "## Figures", ""]
    for s in result["config"]["suites"]:
        for kind, what in (("bar", "E_bar per entry"), ("profile", "performance profile"),
                           ("altitude_error", "altitude error of the leading entries")):  # fmt: skip
            if (DOCS / "leaderboard" / f"{kind}_{s}.png").is_file():
                figures += [f"![{s}: {what}]({kind}_{s}.png)", ""]
    intro = (
        "The committed output of `lucontrol leaderboard` (`docs/leaderboard/leaderboard.json`), "
        "rendered at build time; [how to enter a policy](../entering-the-leaderboard.md).\n\n"
        + (Path(__file__).with_name("leaderboard_intro.md")).read_text()
        + "\n"
    )
    head, _, rest = text.partition("\n")
    return head + "\n\n" + intro + rest + "\n".join(figures)


def main() -> None:
    pages: dict[str, str] = {"envs/index.md": envpages.envs_index()}
    for env_id in envpages.registered_ids():
        pages[envpages.page_path(env_id)] = envpages.env_page(env_id)
    pages["leaderboard/index.md"] = leaderboard_page()
    pages.update(api_pages.api_pages())
    for path, text in pages.items():
        with mkdocs_gen_files.open(path, "w") as f:
            f.write(text)
    nav = _nav_paths(mkdocs_gen_files.config["nav"])
    missing = sorted(set(pages) - nav)
    if missing:
        raise SystemExit(f"generated pages missing from mkdocs.yml's nav: {missing}")


main()
