"""A stop asked for from outside a run's loop, for the processes of a pool (:mod:`.jobs`).

The loops (:mod:`.runner`, :mod:`.active_runner`) look at :func:`asked` after each
generation or round and then stop as at a Ctrl-C: a checkpoint, ``run.json`` marked stopped,
:class:`~.runner.RunStopped`. A pool process's SIGINT only asks; a ``KeyboardInterrupt``
raised by the signal handler itself could land inside numba's dispatch of a compiled call,
which turns it into a ``SystemError`` that no loop handles (the run is then left as a kill
leaves it, marked running). Per process; nothing asks in a process of one's own, where
Ctrl-C raises as usual.
"""

from __future__ import annotations

__all__ = ["ask", "asked"]

_asked = False


def ask() -> None:
    """From now on, every run of this process stops after its generation in progress."""
    global _asked
    _asked = True


def asked() -> bool:
    return _asked
