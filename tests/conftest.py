import signal
import time
from pathlib import Path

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


MASK64 = (1 << 64) - 1


def _splitmix_unit(seed: int, tag: int) -> float:
    """Vigna's splitmix64 output for state ``seed ^ tag`` as a uniform in [0, 1) (top 53
    bits), in Python integers: the readable twin of the training episodes' hash masks."""
    z = ((seed ^ tag) + 0x9E3779B97F4A7C15) & MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
    z ^= z >> 31
    return (z >> 11) / 2.0**53


@pytest.fixture
def splitmix_unit():
    """``splitmix_unit(seed, tag) -> float``: see :func:`_splitmix_unit`."""
    return _splitmix_unit


def certificate_and_random(layout, rng, n: int) -> np.ndarray:
    """``n`` genomes of ``layout``: the hand-built LRNN certificate in row 0 (it follows the
    sequence, so its episodes visit every landmark), uniform random genomes after it."""
    from evobrains.experiments.capi_doya_2005.certificates import lrnn_certificate

    g = rng.uniform(layout.low, layout.high, size=(n, layout.size))
    g[0] = lrnn_certificate()
    return g


def kill_after_rows(proc, root, rows):
    """SIGKILL once ``rows`` metrics rows (over all run directories below ``root``) exist."""
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        n = 0
        for m in Path(root).rglob("metrics.csv"):
            try:
                n += len(m.read_text().splitlines()) - 1
            except OSError:
                pass
        if n >= rows:
            proc.kill()
            break
        time.sleep(0.005)
    proc.wait()
    return proc.returncode == -signal.SIGKILL
