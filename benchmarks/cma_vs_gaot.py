"""CMA-ES (the ``cma`` package, through ``evobrains.evaluate_genomes``) against the GAOT GA on
the LRNN changing-environment foraging task, at the same evaluation budget, over several seeds.

.venv/bin/python benchmarks/cma_vs_gaot.py [--seeds 10] [--population 500] [--generations 100]

For each run seed: GAOT with the preset's Table 1 settings (population x generations, lazy
evaluation, so its budget B is the evaluations it makes); then CMA-ES with the same B genome
evaluations (examples/cma_foraging.py). Every evaluation is one episode; each algorithm's
pick is its genome with the best in-run fitness, scored on 20 fresh test episodes (the same
episode seeds for both). Prints the markdown table of docs/optimizers.md.
"""

import argparse
import os
import sys

# CMA's eigendecompositions (G x G, G ~ 150) are too small to gain from BLAS threads, which
# contend with numba's rollout threads on small machines (0.5 s instead of 3 ms per call).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
import time
from pathlib import Path

import numpy as np

import evobrains
import evobrains.interop
from evobrains import seeding
from evobrains.config import load_config
from evobrains.evolution import GaotGA

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from cma_foraging import TEST_GENERATION, run_cma  # noqa: E402

PRESET = "foraging-lrnn-changing"
TEST_EPISODES = 20


def run_gaot(config, seed):
    cfg = config.with_run(seed=seed)
    problem = evobrains.interop.problem_for(cfg, seed=seed)
    ga = GaotGA(
        problem.layout,
        cfg.algorithm,
        population=cfg.run.population,
        generations=cfg.run.generations,
        rng=seeding.generator(seed, seeding.ALGORITHM),
    )
    while not ga.done:
        req = ga.ask()  # exactly the evaluations `evobrains run` makes
        ids, phases = req.seed_rows()
        f = evobrains.evaluate_genomes(
            cfg, req.genomes, seed=seed, generation=req.generation, ids=ids, phase=phases
        )
        ga.tell(f)
    x, fbest = ga.best()
    test = evobrains.evaluate_genomes(
        cfg, x, seed=seed, episodes=TEST_EPISODES, generation=TEST_GENERATION
    )[0]
    return {"best_fitness": fbest, "test_fitness": float(test), "evaluations": ga.evaluations}


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--population", type=int, default=500)
    ap.add_argument("--generations", type=int, default=100)
    a = ap.parse_args()
    config = load_config(PRESET, [f"population={a.population}", f"generations={a.generations}"])
    rows = {"GAOT GA (Table 1)": [], "CMA-ES (cma, default popsize)": []}
    budgets, walls = [], {k: 0.0 for k in rows}
    for seed in range(a.seeds):
        t = time.perf_counter()
        g = run_gaot(config, seed)
        walls["GAOT GA (Table 1)"] += time.perf_counter() - t
        t = time.perf_counter()
        c = run_cma(
            config.with_run(seed=seed),
            seed=seed,
            evaluations=g["evaluations"],
            test_episodes=TEST_EPISODES,
            verbose=False,
        )
        walls["CMA-ES (cma, default popsize)"] += time.perf_counter() - t
        budgets.append(g["evaluations"])
        rows["GAOT GA (Table 1)"].append(g)
        rows["CMA-ES (cma, default popsize)"].append(c)
        print(
            f"seed {seed}: budget {g['evaluations']} evaluations; GAOT test "
            f"{g['test_fitness']:.2f}, CMA-ES test {c['test_fitness']:.2f}",
            file=sys.stderr,
        )
    print(
        f"Task {PRESET} (T = 2000 steps), GAOT population {a.population} x {a.generations} "
        f"generations; budget per run {min(budgets)}-{max(budgets)} one-episode evaluations "
        f"(both algorithms the same per seed); seeds 0-{a.seeds - 1}; test = mean over "
        f"{TEST_EPISODES} fresh episodes of the best in-run genome.\n"
    )
    print(
        "| algorithm | test fitness, mean +- sd | median | per seed | in-run best, mean | wall s |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for name, rs in rows.items():
        t = np.array([r["test_fitness"] for r in rs])
        b = np.array([r["best_fitness"] for r in rs])
        per = ", ".join(f"{v:.2f}" for v in t)
        print(
            f"| {name} | {t.mean():.2f} +- {t.std(ddof=1) if t.size > 1 else 0:.2f} | "
            f"{np.median(t):.2f} | {per} | {b.mean():.1f} | {walls[name]:.0f} |"
        )


if __name__ == "__main__":
    main()
