"""``python -m evobrains.cli``: the ``evobrains`` command."""

from . import main

raise SystemExit(main())
