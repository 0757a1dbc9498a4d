import numpy as np
import pytest


class ScriptedRng:
    """A stand-in Generator that returns scripted draws, for hand-computed operator cases."""

    def __init__(self, randoms=(), integers=()):
        self._r = list(randoms)
        self._i = list(integers)

    def random(self, size=None):
        if size is None:
            return self._r.pop(0)
        n = int(np.prod(size))
        vals, self._r = self._r[:n], self._r[n:]
        return np.array(vals, dtype=float).reshape(size)

    def integers(self, low, high=None, size=None):
        if size is None:
            v = self._i.pop(0)
            assert (low <= v < high) if high is not None else (0 <= v < low)
            return v
        n = int(np.prod(size))
        vals, self._i = self._i[:n], self._i[n:]
        return np.array(vals).reshape(size)


@pytest.fixture
def scripted():
    return ScriptedRng
