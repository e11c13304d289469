"""``python -m chainedform``: the command line."""

from .cli import main

raise SystemExit(main())
