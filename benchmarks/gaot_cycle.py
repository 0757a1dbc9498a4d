"""GAOT's reproduction cycle alone: ask/tell of the paper's GA with random fitness, the
compiled cycle (``GaotGA(compiled=True)``: gaot_head and gaot_tail) against its Python
reference (``compiled=False``: the readable operators), in one run.

.venv/bin/python benchmarks/gaot_cycle.py [--preset foraging-lrnn-changing] [--generations 100]

Both drive the same generations from the same seed (the results are the same bit for bit,
tests/test_gaot_tail.py), so the difference is the Python the compiled cycle saves. Fitness
comes from a generator of its own, no episodes are run: what a generation of the paper's GA
costs beside its kernel calls (docs/performance.md, session 15).
"""

import argparse
import time

import numpy as np

from evobrains import seeding
from evobrains.bench.machine import cpu_info
from evobrains.config import load_config
from evobrains.evolution import GaotGA
from evobrains.tasks import build_problem


def ms_a_generation(layout, params, population, generations, compiled, warm=3):
    ga = GaotGA(layout, params, population=population, generations=generations,
                rng=seeding.generator(0), compiled=compiled)  # fmt: skip
    fit = np.random.default_rng(5)
    for _ in range(1 + warm):  # the initial population, then cycles that load the kernels
        req = ga.ask()
        ga.tell(fit.normal(size=len(req.ids)))
    start = ga.generation
    t0 = time.perf_counter()
    while not ga.done:
        req = ga.ask()
        ga.tell(fit.normal(size=len(req.ids)))
    return (time.perf_counter() - t0) / max(1, ga.generation - start) * 1e3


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
        ms = ms_a_generation(layout, cfg.algorithm, cfg.run.population, cfg.run.generations,
                             compiled)  # fmt: skip
        print(f"  {'compiled' if compiled else 'Python reference'}: {ms:.3f} ms a generation")


if __name__ == "__main__":
    main()
