"""Tune a brain's certificate on each layout with CMA-ES: how far its constructions reach when
every weight may move (a lower bound of what the brain can represent there, like the LRNN's
motor-gain ceilings of the strong report, but with all the connection weights free).

From a construction of ``certificates.certificates_for`` (``own``, or ``pose memory``: the
FFNN's memoryless rules), CMA-ES (the ``cma`` package, the ``interop`` extra) moves the
weight segments (``w_ih``, ``w_ho`` and the GRNN's ``w_ch``; the structure stays) inside their
bounds to maximise the mean fitness on 40 *tuning* episodes of the layout (after the 24 the
FFNN's distillation fitted on), population 24; the best is then measured on the 20 test
episodes and on 200 confirmation episodes, which nothing has seen::

    .venv/bin/python examples/tune_certificates.py --brain ffnn --start "pose memory" \\
        --env changing --layouts 0-9

About 35 s a layout for the FFNN and 60 s for the GRNN on one Zen 3 core (150 iterations).
"""

from __future__ import annotations

import argparse
import os
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # CMA's small eigendecompositions

import numpy as np  # noqa: E402

from evobrains.experiments.capi_doya_2005.certificates import certificates_for  # noqa: E402
from evobrains.experiments.capi_doya_2005.levels import _mean_fitness  # noqa: E402
from evobrains.experiments.capi_doya_2005.pose_memory import DISTIL_EPISODES  # noqa: E402
from evobrains.interop import problem_for  # noqa: E402
from evobrains.seeding import confirmation_seeds, held_out_seeds, tuning_seeds  # noqa: E402

try:
    import cma
except ImportError as e:  # pragma: no cover - the interop extra brings it
    raise SystemExit("this example needs `cma`: pip install -e '.[interop]'") from e

WEIGHTS = ("w_ih", "w_ho", "w_ch")
TUNING = 40


def mean_fitness(pr: Any, genomes: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    return _mean_fitness(pr, seeds)(np.atleast_2d(genomes))


def tune(brain: str, env: str, start: str, layout: int, iterations: int, sigma: float) -> dict:
    pr = problem_for(f"foraging-{brain}-{env}", seed=layout)
    g0 = certificates_for(brain, pr.landmarks)[start].copy()
    lay = pr.layout
    free = np.concatenate([np.arange(lay.size)[lay.slice(n)] for n in WEIGHTS if n in lay.names])
    seeds = tuning_seeds(layout, DISTIL_EPISODES + TUNING)[DISTIL_EPISODES:]

    def genomes(x: np.ndarray) -> np.ndarray:
        g = np.repeat(g0[None], len(x), axis=0)
        g[:, free] = x
        return g

    bounds = [list(lay.low[free]), list(lay.high[free])]
    opts = {"bounds": bounds, "popsize": 24, "seed": 1 + layout, "verbose": -9}
    es = cma.CMAEvolutionStrategy(g0[free], sigma, opts)
    for _ in range(iterations):
        x = np.array(es.ask())
        es.tell(list(x), list(-mean_fitness(pr, genomes(x), seeds)))
    best = genomes(es.result.xbest[None])[0]
    # CMA never scores its start: keep the construction when no sample beat it
    if -es.result.fbest < mean_fitness(pr, g0, seeds)[0]:
        best = g0
    conf = confirmation_seeds(layout, 200)
    f, c = pr.evaluate_visits(np.repeat(best[None], len(conf), axis=0), conf[:, None])
    c = c.reshape(-1, c.shape[-1]).sum(axis=0)
    return {
        "layout": layout,
        "start_test": float(mean_fitness(pr, g0, held_out_seeds(layout, 20))[0]),
        "test": float(mean_fitness(pr, best, held_out_seeds(layout, 20))[0]),
        "confirm": float(f.mean()),
        "alternation": float(c[3] / c[2]) if c[2] else float("nan"),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--brain", choices=("ffnn", "grnn", "lrnn"), default="ffnn")
    ap.add_argument("--env", choices=("fixed", "changing"), default="changing")
    ap.add_argument("--start", default="pose memory", help="own or pose memory")
    ap.add_argument("--layouts", default="0-9", help="run seeds: 0-9, or 0,3,5")
    ap.add_argument("--iterations", type=int, default=150)
    ap.add_argument("--sigma", type=float, default=1.0, help="CMA's initial step")
    args = ap.parse_args()
    lo, _, hi = args.layouts.partition("-")
    layouts = range(int(lo), int(hi) + 1) if hi else [int(v) for v in lo.split(",")]
    rows = []
    for layout in layouts:
        rows.append(tune(args.brain, args.env, args.start, layout, args.iterations, args.sigma))
        r = rows[-1]
        print(
            f"layout {layout}: {r['start_test']:.2f} -> test {r['test']:.2f}, "
            f"confirmation {r['confirm']:.2f}, alternation {r['alternation']:.2f}",
            flush=True,
        )
    means = {k: np.mean([r[k] for r in rows]) for k in ("start_test", "test", "confirm",
                                                        "alternation")}  # fmt: skip
    print(
        f"{args.brain} {args.env} from {args.start!r} (sigma {args.sigma:g}), {len(rows)} layouts: "
        + ", ".join(f"{k} {v:.2f}" for k, v in means.items())
    )


if __name__ == "__main__":
    main()
