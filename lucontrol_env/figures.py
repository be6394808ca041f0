"""Matplotlib for the project's figures, imported on first use with the file-only Agg backend."""

from __future__ import annotations

from typing import Any


def pyplot() -> Any:
    """``matplotlib.pyplot`` with the Agg backend (figures are written to files, never shown).

    Raises:
        ImportError: If matplotlib is not installed, with the install command.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ImportError("plots need matplotlib: pip install 'lucontrol[dev]'") from exc
    return plt
