"""``python -m benchmarks.cli``: the ``lucontrol`` command."""

from benchmarks.cli.main import main

raise SystemExit(main())
