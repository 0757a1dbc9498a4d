"""Evolve a foraging brain with an evosax strategy (JAX) through evobrains' evaluation.

evosax's strategies are ask/tell: ``ask`` proposes a population, ``tell`` takes its fitness.
The genomes live in ``evobrains.genome_bounds(preset)``, whose genes have different ranges
(weights -10..10, thresholds and initial states 0..1, unit counts 0..5), so the strategy
searches the unit cube's centred form u in [-1, 1]^G and the genome is
``centre + u * half_range``; ``evaluate_genomes(..., out_of_bounds="clip")`` clips the samples
that leave the box. evosax minimises, evobrains' fitness is maximised: the strategy is told
the negative. Needs evosax (and jax)::

    python examples/evosax_foraging.py --budget 3000                    # evaluations
    python examples/evosax_foraging.py --strategy Sep_CMA_ES --popsize 32

It prints the best in-run fitness every 20 generations, then the best genome's mean over 20
fresh test episodes (the seeds ``examples/cma_foraging.py`` scores on).
"""

from __future__ import annotations

import argparse
import os
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("JAX_PLATFORMS", "cpu")

import numpy as np  # noqa: E402

import evobrains  # noqa: E402

try:
    import jax
    import jax.numpy as jnp
    from evosax import algorithms
except ImportError:  # pragma: no cover - depends on the install
    raise SystemExit("this example needs evosax (JAX): pip install evosax") from None

TEST_GENERATION = 10**6  # episode seeds no search generation draws (as examples/cma_foraging.py)


def run_evosax(
    preset: str = "foraging-lrnn-changing",
    *,
    strategy: str = "CMA_ES",
    seed: int = 0,
    budget: int = 3000,
    popsize: int = 18,
    sigma: float = 0.5,
    episodes: int = 1,
    test_episodes: int = 20,
    verbose: bool = True,
) -> dict[str, Any]:
    """``strategy`` (a class of ``evosax.algorithms``) on ``preset``'s genomes until
    ``budget`` genome evaluations are spent; each generation draws fresh episodes.

    ``sigma`` is the initial step in u (0.5: a quarter of each gene's range). Returns the best
    genome by in-run fitness, that fitness, its test fitness and the evaluations used.
    """
    low, high = evobrains.genome_bounds(preset)
    centre, half = (low + high) / 2, (high - low) / 2
    es = getattr(algorithms, strategy)(population_size=popsize, solution=jnp.zeros(low.size))
    params = es.default_params.replace(std_init=jnp.asarray(sigma))
    key = jax.random.key(seed)
    key, k_init = jax.random.split(key)
    state = es.init(k_init, jnp.zeros(low.size), params)
    used, gen = 0, 0
    best_x, best_f = None, -np.inf
    while used + popsize <= budget:
        key, k_ask, k_tell = jax.random.split(key, 3)
        u, state = es.ask(k_ask, state, params)
        xs = centre + np.asarray(u, dtype=np.float64) * half
        f = evobrains.evaluate_genomes(
            preset, xs, seed=seed, episodes=episodes, generation=gen, out_of_bounds="clip"
        )
        state, _ = es.tell(k_tell, u, jnp.asarray(-f), state, params)  # evosax minimises
        used += popsize
        k = int(np.argmax(f))
        if f[k] > best_f:
            best_x, best_f = np.clip(xs[k], low, high), float(f[k])
        if verbose and gen % 20 == 0:
            print(
                f"generation {gen:4d}  evaluations {used:6d}  best {best_f:6.1f}  "
                f"mean {f.mean():6.2f}"
            )
        gen += 1
    if best_x is None:
        raise ValueError(f"budget: got {budget}; allowed: at least one population ({popsize})")
    test = evobrains.evaluate_genomes(
        preset, best_x[None], seed=seed, episodes=test_episodes, generation=TEST_GENERATION
    )
    return {
        "best_genome": best_x,
        "best_fitness": best_f,
        "test_fitness": float(test[0]),
        "evaluations": used,
        "generations": gen,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--preset", default="foraging-lrnn-changing")
    ap.add_argument("--strategy", default="CMA_ES", help="a class of evosax.algorithms")
    ap.add_argument("--seed", type=int, default=0, help="run seed (layout, episodes, key)")
    ap.add_argument("--budget", type=int, default=3000, help="genome evaluations to spend")
    ap.add_argument("--popsize", type=int, default=18)
    ap.add_argument("--sigma", type=float, default=0.5, help="initial step in [-1, 1] units")
    ap.add_argument("--test-episodes", type=int, default=20)
    a = ap.parse_args()
    r = run_evosax(
        a.preset,
        strategy=a.strategy,
        seed=a.seed,
        budget=a.budget,
        popsize=a.popsize,
        sigma=a.sigma,
        test_episodes=a.test_episodes,
    )
    print(
        f"done: {r['evaluations']} evaluations in {r['generations']} generations; best in-run "
        f"fitness {r['best_fitness']:.1f}; its mean over {a.test_episodes} fresh episodes "
        f"{r['test_fitness']:.2f}"
    )


if __name__ == "__main__":
    main()
