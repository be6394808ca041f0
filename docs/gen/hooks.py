"""MkDocs hooks: no page may show a Sphinx role (``:class:`...``` and the like) as raw text.

The docstrings name code in backticks; a role left in one (or in a page) would reach the HTML as
text, so the build warns, and ``mkdocs build --strict`` fails.
"""

from __future__ import annotations

import logging
import re
from typing import Any

log = logging.getLogger("mkdocs.hooks.no_raw_roles")

#: A Sphinx role as it reaches the HTML: ``:func:`` then a backtick or the code element Markdown makes of it.
RAW_ROLE = re.compile(r":(?:py:)?(?:class|func|mod|meth|attr|data|exc|obj|ref|doc):(?:`|<code>)")


def on_page_content(html: str, page: Any, **kwargs: Any) -> str:
    """Warn (a failure under ``--strict``) for every raw role on the page."""
    for m in RAW_ROLE.finditer(html):
        context = html[max(0, m.start() - 60) : m.end() + 40].replace("\n", " ")
        log.warning("raw Sphinx role on %s: ...%s...", page.file.src_uri, context)
    return html
