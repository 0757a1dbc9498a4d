"""GAOT's reproduction cycle alone: ask/tell of the paper's GA with random fitness, the
compiled cycle (``GaotGA(compiled=True)``: gaot_head and gaot_tail) against its Python
reference (``compiled=False``: the readable operators), in one run.

.venv/bin/python benchmarks/gaot_cycle.py [--preset foraging-lrnn-changing] [--generations 100]

Both drive the same generations from the same seed (the results are the same bit for bit,
tests/test_gaot_tail.py), so the difference is the Python the compiled cycle saves. Fitness
comes from a generator of its own, no episodes are run: what a generation of the paper's GA
costs beside its kernel calls (docs/performance.md, session 15). ``evobrains bench`` reports
the same figure for the paper GA (``cycle_ms``), at 30 generations.
"""

import argparse

from evobrains.bench.machine import cpu_info
from evobrains.bench.search import gaot_cycle_ms
from evobrains.config import load_config
from evobrains.tasks import build_problem


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="foraging-lrnn-changing")
    ap.add_argument("--generations", type=int, default=100)
    args = ap.parse_args()
    cfg = load_config(args.preset, [f"generations={args.generations}"], seed=0)
    layout = build_problem(cfg.problem_spec(training=True)).layout
    cpu = cpu_info()
    print(f"{args.preset}: population {cfg.run.population}, {layout.size} genes; "
          f"{cpu['model']} ({cpu['family_model_stepping']})")  # fmt: skip
    for compiled in (False, True, False, True):
        ms = gaot_cycle_ms(layout, cfg.algorithm, cfg.run.population, cfg.run.generations,
                           compiled=compiled)  # fmt: skip
        print(f"  {'compiled' if compiled else 'Python reference'}: {ms:.3f} ms a generation")


if __name__ == "__main__":
    main()
