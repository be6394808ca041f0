"""The ``lucontrol`` command line (``benchmarks.cli.main``), one module per subcommand."""

from benchmarks.cli.main import UsageError, build_parser, main

__all__ = ["UsageError", "build_parser", "main"]
