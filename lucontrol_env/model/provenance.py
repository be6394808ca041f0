"""What a result was made with: the package version and the SHA-256 of the airframe tables.

Every result file (reproduction, leaderboard, Monte-Carlo, an agent's metadata) carries
``model_stamp``; reading one back, ``stamp_mismatch`` says in one line when it came from
other tables or another version than the ones installed, and ``warn_if_other_model`` warns
with that line (``OtherModelWarning``). The tables' hash names the dynamics: two results
with the same hash flew the same aircraft.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

from lucontrol_env._version import __version__ as PACKAGE_VERSION
from lucontrol_env.model.airframe import load_airframe


class OtherModelWarning(UserWarning):
    """A result or an agent made with other airframe tables (or another version) than these."""


def model_stamp() -> dict[str, str]:
    """``{"lucontrol_version": ..., "tables_sha256": ...}`` of the installed package and tables."""
    return {"lucontrol_version": PACKAGE_VERSION, "tables_sha256": load_airframe().tables_sha256}


def stamp_mismatch(stamp: Mapping[str, Any] | None, what: str) -> str | None:
    """A one-line note when ``stamp`` names other tables or another version, else ``None``.

    Args:
        stamp: A mapping with ``tables_sha256`` and ``lucontrol_version`` (either may be absent).
        what: What carries the stamp, for the message (``"agent ppo-climb-s0"``).
    """
    here = model_stamp()
    stamp = stamp or {}
    tables = stamp.get("tables_sha256")
    if tables is None:
        return f"{what} records no tables_sha256: it may come from other tables than {here['tables_sha256'][:12]}"
    if tables != here["tables_sha256"]:
        return (
            f"{what} was made on tables {str(tables)[:12]}, these are {here['tables_sha256'][:12]}: "
            "its numbers come from another aircraft model"
        )
    version = stamp.get("lucontrol_version")
    if version is not None and version != here["lucontrol_version"]:
        return f"{what} was made with lucontrol {version}, this is {here['lucontrol_version']}"
    return None


def warn_if_other_model(stamp: Mapping[str, Any] | None, what: str, stacklevel: int = 2) -> bool:
    """Warn (``OtherModelWarning``) with ``stamp_mismatch``'s line; True if it warned."""
    note = stamp_mismatch(stamp, what)
    if note is not None:
        warnings.warn(note, OtherModelWarning, stacklevel=stacklevel + 1)
    return note is not None
