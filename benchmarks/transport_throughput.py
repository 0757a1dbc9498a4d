"""Robot-steps/s of the transport team kernel vs a plain dense numba baseline.

.venv/bin/python benchmarks/transport_throughput.py [--json] [--quick]
"""

import sys

from evobrains.bench.transport import run

if __name__ == "__main__":
    run(json="--json" in sys.argv, quick="--quick" in sys.argv)
