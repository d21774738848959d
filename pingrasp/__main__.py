"""``python -m pingrasp``: the same as the ``pingrasp`` command."""

from .cli.main import main

raise SystemExit(main())
