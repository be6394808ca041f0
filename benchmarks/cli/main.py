"""The ``lucontrol`` command: the top of the layers.

Every subcommand is one module of ``benchmarks.cli`` with ``register(subparsers)``, named in
``COMMANDS`` (the one table of subcommands; nothing is discovered). Only the module of the
subcommand being run is imported, so ``lucontrol fly`` never loads the training stack. Bad
arguments or inputs (including files that cannot be read or written) get one line on stderr and
exit code 2, never a traceback (set ``LUCONTROL_DEBUG=1`` to see one). A warning is one line too,
``lucontrol <command>: warning: ...``, each distinct one printed once.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from typing import Any

#: Subcommand name -> (module that registers it, one-line help shown before the module loads).
COMMANDS: dict[str, tuple[str, str]] = {
    "bench": ("benchmarks.cli.bench", "speed benchmark against Gymnasium's Pendulum-v1"),
    "envelope": ("benchmarks.cli.model", "maximum level Mach against altitude and the ceiling"),
    "fly": ("benchmarks.cli.fly", "fly one episode with a policy and print its metrics"),
    "leaderboard": (
        "benchmarks.cli.leaderboard",
        "score every policy (Lu I-III, open loop, pretrained agents, yours) on the suites",
    ),
    "montecarlo": (
        "benchmarks.cli.montecarlo",
        "N randomised climbs of a Lu controller in one batched env (paper's ranges)",
    ),
    "oracle": (
        "benchmarks.cli.oracle",
        "best achievable flight of a task (optimal control, replayed through the env)",
    ),
    "reproduce": ("benchmarks.cli.reproduce", "run the paper's experiments and write a report"),
    "report": (
        "benchmarks.cli.report",
        "the studies behind the README's numbers (airframe, oracle bounds, ...)",
    ),
    "ship": (
        "benchmarks.cli.ship",
        "copy a finished training run into baselines/pretrained/ with its metadata and evaluation",
    ),
    "sweep": (
        "benchmarks.cli.sweep",
        "train algorithms x seeds as Ray Tune trials, resumable; seed statistics on the suites",
    ),
    "train": (
        "benchmarks.cli.train",
        "train a Stable-Baselines3 agent (PPO, SAC, TD3) on a LuControl env",
    ),
    "trajopt": (
        "benchmarks.cli.trajopt",
        "regenerate the minimum-time-climb reference (or the F-4 check)",
    ),
    "trim": ("benchmarks.cli.model", "trimmed level flight at an altitude and Mach number"),
}


class UsageError(ValueError):
    """A problem with what the user asked for; reported in one line, exit code 2."""


_ROLE = re.compile(r":(?:data|class|func|meth|mod|attr|obj|const):`~?([^`]+)`")


def terminal_text(text: str) -> str:
    """Docstring reST as plain terminal text: ````x```` -> ``x``, ````a.B```` -> ``B``; a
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


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The top-level parser: every subcommand in full, or only ``command`` in full (the others
    listed with their one-line help, their modules not imported)."""
    parser = _Parser(prog="lucontrol", description=terminal_text(__doc__.splitlines()[0]))
    parser.add_argument("--version", action="version", version=f"lucontrol {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    wanted = {m for name, (m, _) in COMMANDS.items() if command in (None, name)}
    for name, (module_name, help_text) in COMMANDS.items():
        if name in sub.choices:
            continue
        if module_name in wanted:
            importlib.import_module(module_name).register(sub)
        else:
            sub.add_parser(name, help=help_text)
    for choice in sub._choices_actions:  # the one-line help of each subcommand
        choice.help = terminal_text(choice.help or "")
    return parser


def _command_of(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` names (its first argument that is not an option), if any."""
    for arg in argv:
        if not arg.startswith("-"):
            return arg if arg in COMMANDS else None
    return None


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


def _one_line_warnings(command: str) -> Any:
    """A ``warnings.showwarning`` that writes each distinct warning once, on one line."""
    seen: set[str] = set()

    def show(message: Any, category: Any, filename: str, lineno: int, *rest: Any) -> None:
        text = str(message).splitlines()[0] if str(message) else category.__name__
        if text not in seen:
            seen.add(text)
            sys.stderr.write(f"lucontrol {command}: warning: {text}\n")

    return show


def importable_working_folder() -> None:
    """Put the current working folder first on ``sys.path`` if it is not on it, as ``python -m``
    does, so that ``--policy mymodule:obj`` finds ``./mymodule.py`` (and worker processes, which
    inherit the path, find it too)."""
    try:
        cwd = os.getcwd()
    except OSError:  # the folder was removed: nothing to import from
        return
    on_path = {os.path.abspath(p or os.curdir) for p in sys.path}
    if cwd not in on_path:
        sys.path.insert(0, cwd)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    importable_working_folder()
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command_of(argv) or "")
    args = parser.parse_args(argv)
    user_errors: tuple[type[Exception], ...] = (
        UsageError, ValueError, OSError, ImportError, *_library_user_errors(),
    )  # fmt: skip
    previous = None
    shown = warnings.showwarning
    if not os.environ.get("LUCONTROL_DEBUG"):
        warnings.showwarning = _one_line_warnings(args.command)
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
        warnings.showwarning = shown
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
