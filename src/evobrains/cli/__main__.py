"""``python -m evobrains.cli``: the ``evobrains`` command."""

from . import main

if __name__ == "__main__":  # a module walk that imports this file runs nothing
    raise SystemExit(main())
