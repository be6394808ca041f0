"""The API reference: one page per package of ``lucontrol_env``, ``baselines`` and
``benchmarks``, with every public module rendered from its docstrings by mkdocstrings."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("lucontrol_env", "baselines", "benchmarks")


def modules_by_package() -> dict[str, list[str]]:
    """Package -> its public modules (dotted names), in file order; private modules left out."""
    out: dict[str, list[str]] = {}
    for top in PACKAGES:
        for init in sorted((ROOT / top).rglob("__init__.py")):
            pkg_dir = init.parent
            package = ".".join(pkg_dir.relative_to(ROOT).parts)
            mods = [package]
            for f in sorted(pkg_dir.glob("*.py")):
                if not f.stem.startswith("_"):
                    mods.append(f"{package}.{f.stem}")
            out[package] = mods
    return out


def page_path(package: str) -> str:
    """The API page of ``package``."""
    return f"api/{package}.md"


def api_pages() -> dict[str, str]:
    """Page path -> Markdown of every package page."""
    pages = {}
    for package, mods in modules_by_package().items():
        lines = [f"# `{package}`", ""]
        for m in mods:
            lines += [f"::: {m}", ""]
        pages[page_path(package)] = "\n".join(lines)
    return pages
