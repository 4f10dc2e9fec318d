"""``python -m modellib``: the ``procmod`` command line."""

from .cli import main

raise SystemExit(main())
