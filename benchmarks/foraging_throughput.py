"""Foraging kernel throughput vs a plain numba prange kernel (same run, same work).

.venv/bin/python benchmarks/foraging_throughput.py [--json] [--quick]
"""

import argparse

from evobrains.bench.foraging import run

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    run(json=a.json, quick=a.quick)
