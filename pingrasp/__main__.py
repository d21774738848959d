"""``python -m pingrasp``: the same as the ``pingrasp`` command."""

from .cli import main

raise SystemExit(main())
