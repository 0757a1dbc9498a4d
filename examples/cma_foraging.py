"""Evolve a foraging brain with CMA-ES (the ``cma`` package) through evobrains' evaluation.

Any ask/tell optimizer plugs in the same way: it proposes genomes inside
``evobrains.genome_bounds(preset)``, and ``evobrains.evaluate_genomes`` scores them on the
preset's world and brain, exactly as ``evobrains run`` would. Run it (the ``interop`` extra
brings ``cma``)::

    .venv/bin/python examples/cma_foraging.py --preset foraging-lrnn-changing --evaluations 3000

It prints the best fitness every few generations, then the best genome's mean fitness on 20
fresh test episodes.
"""

from __future__ import annotations

import argparse
import os
from typing import Any

# CMA's eigendecompositions (G x G, G ~ 150) are too small to gain from BLAS threads, which
# contend with numba's rollout threads on small machines (0.5 s instead of 3 ms per call).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

import evobrains

try:
    import cma
except ImportError:  # pragma: no cover - depends on the install
    raise SystemExit("this example needs cma: pip install 'evobrains[interop]'") from None

TEST_GENERATION = 10**6  # episode seeds no search generation draws


def run_cma(
    preset: str,
    *,
    seed: int = 0,
    evaluations: int = 3000,
    popsize: int | None = None,
    sigma: float = 0.25,
    episodes: int = 1,
    test_episodes: int = 20,
    verbose: bool = True,
) -> dict[str, Any]:
    """CMA-ES on ``preset``'s genomes until ``evaluations`` genome evaluations are spent.

    Starts at the centre of the genome box with per-gene step ``sigma * (high - low)``; every
    generation draws fresh episodes (its own ``generation`` counter). Returns the best
    genome by in-run fitness, that fitness, its mean over ``test_episodes`` fresh episodes,
    the distribution mean's test fitness and the evaluations used.
    """
    low, high = evobrains.genome_bounds(preset)
    opts = {
        "bounds": [low.tolist(), high.tolist()],
        "CMA_stds": ((high - low) * sigma).tolist(),
        "seed": seed + 1,  # cma reads 0 as "seed from the clock"
        "verbose": -9,
    }
    if popsize is not None:
        opts["popsize"] = popsize
    es = cma.CMAEvolutionStrategy(((low + high) / 2).tolist(), 1.0, opts)
    used, gen = 0, 0
    best_x, best_f = None, -np.inf
    while used < evaluations:
        xs = np.clip(np.array(es.ask()), low, high)
        xs = xs[: evaluations - used] if used + len(xs) > evaluations else xs
        f = evobrains.evaluate_genomes(preset, xs, seed=seed, episodes=episodes, generation=gen)
        used += len(xs)
        if len(xs) == es.popsize:
            es.tell(list(xs), list(-f))  # cma minimises; evobrains maximises fitness
        k = int(np.argmax(f))
        if f[k] > best_f:
            best_x, best_f = xs[k].copy(), float(f[k])
        if verbose and gen % 20 == 0:
            print(
                f"generation {gen:4d}  evaluations {used:6d}  best {best_f:6.1f}  "
                f"mean {f.mean():6.2f}"
            )
        gen += 1
    test = evobrains.evaluate_genomes(
        preset,
        # es.mean lies in CMA's internal coordinates when bounds are given (it can leave the
        # box); xfavorite is the distribution mean mapped into the box
        np.stack([best_x, np.asarray(es.result.xfavorite)]),
        seed=seed,
        episodes=test_episodes,
        generation=TEST_GENERATION,
    )
    return {
        "best_genome": best_x,
        "best_fitness": best_f,
        "test_fitness": float(test[0]),
        "mean_test_fitness": float(test[1]),
        "evaluations": used,
        "generations": gen,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--preset", default="foraging-lrnn-changing")
    ap.add_argument("--seed", type=int, default=0, help="run seed (layout and episodes)")
    ap.add_argument("--evaluations", type=int, default=3000, help="genome evaluations to spend")
    ap.add_argument("--popsize", type=int, default=None, help="CMA population (default: cma's)")
    ap.add_argument("--sigma", type=float, default=0.25, help="initial step, x gene range")
    a = ap.parse_args()
    r = run_cma(a.preset, seed=a.seed, evaluations=a.evaluations, popsize=a.popsize, sigma=a.sigma)
    print(
        f"done: {r['evaluations']} evaluations in {r['generations']} generations; best in-run "
        f"fitness {r['best_fitness']:.1f}; its mean over 20 fresh episodes "
        f"{r['test_fitness']:.2f} (distribution mean: {r['mean_test_fitness']:.2f})"
    )


if __name__ == "__main__":
    main()
