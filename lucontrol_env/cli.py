"""The ``lucontrol`` command.

Subcommands live in :mod:`lucontrol_env.commands` (and :mod:`baselines.commands`,
:mod:`benchmarks.commands` when installed), one module each with ``register(subparsers)``; each
registers a parser whose ``func`` runs it. Bad arguments or inputs (including files that cannot be
read or written) get one line on stderr and exit code 2, never a traceback (set
``LUCONTROL_DEBUG=1`` to see one).
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import re
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

COMMAND_PACKAGES = ("lucontrol_env.commands", "baselines.commands", "benchmarks.commands")


class UsageError(ValueError):
    """A problem with what the user asked for; reported in one line, exit code 2."""


_ROLE = re.compile(r":(?:data|class|func|meth|mod|attr|obj|const):`~?([^`]+)`")


def terminal_text(text: str) -> str:
    """Docstring reST as plain terminal text: ````x```` -> ``x``, ``:class:`a.B``` -> ``B``; a
    parenthesis holding only a cross-reference is dropped."""
    text = re.sub(r"\s*\(:(?:data|class|func|meth|mod|attr|obj|const):`[^`]+`\)", "", text)
    text = _ROLE.sub(lambda m: m.group(1).rsplit(".", 1)[-1], text)
    return re.sub(r"``([^`]+)``", r"\1", text)


class _HelpFormatter(argparse.HelpFormatter):
    """Plain text, and each option's default appended when it has one worth showing."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = terminal_text(action.help or "")
        default = action.default
        shown = not (default is None or isinstance(default, bool) or default == [])
        shown = shown and default is not argparse.SUPPRESS
        if action.option_strings and shown and "default" not in text and "%(default)" not in text:
            text += " (default: %(default)s)"
        return text

    def _format_text(self, text: str) -> str:
        return super()._format_text(terminal_text(text))


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _HelpFormatter)
        if kwargs.get("help"):
            kwargs["help"] = terminal_text(kwargs["help"])
        super().__init__(*args, **kwargs)

    def _get_values(self, action: argparse.Action, arg_strings: list[str]) -> Any:
        # argparse drops a lone "--" given as an option's value (--mach=--) and hands the option
        # an empty list instead of refusing it.
        if action.option_strings and action.nargs is None and arg_strings == ["--"]:
            self.error(f"argument {'/'.join(action.option_strings)}: expected a value, got '--'")
        return super()._get_values(action, arg_strings)

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        raise SystemExit(2)


def _version() -> str:
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("lucontrol")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every discovered subcommand."""
    parser = _Parser(prog="lucontrol", description=terminal_text(__doc__.splitlines()[0]))
    parser.add_argument("--version", action="version", version=f"lucontrol {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for package_name in COMMAND_PACKAGES:
        try:
            package = importlib.import_module(package_name)
        except ImportError:
            continue
        for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
            if info.name.startswith("_"):
                continue
            module = importlib.import_module(f"{package_name}.{info.name}")
            register = getattr(module, "register", None)
            if register is not None:
                register(sub)
    for choice in sub._choices_actions:  # the one-line help of each subcommand
        choice.help = terminal_text(choice.help or "")
    return parser


class Terminated(BaseException):
    """SIGTERM arrived: unwind (workers killed, temporary output removed), exit 143."""


def _raise_terminated(signum: int, frame: Any) -> None:
    raise Terminated()


def _library_user_errors() -> tuple[type[Exception], ...]:
    """Errors libraries raise for what the user asked (Gymnasium: unknown env id, bad seed)."""
    try:
        from gymnasium.error import Error as GymnasiumError
    except ImportError:
        return ()
    return (GymnasiumError,)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    user_errors: tuple[type[Exception], ...] = (
        UsageError, ValueError, OSError, ImportError, *_library_user_errors(),
    )  # fmt: skip
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        return int(args.func(args) or 0)
    except Terminated:
        sys.stderr.write(f"lucontrol {args.command}: terminated; no output was changed\n")
        return 143
    except user_errors as exc:
        if os.environ.get("LUCONTROL_DEBUG"):
            raise
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        sys.stderr.write(f"lucontrol {args.command}: error: {message}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("lucontrol: interrupted\n")
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    raise SystemExit(main())
