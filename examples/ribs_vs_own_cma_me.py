"""pyribs' CMA-ME against the project's own, on the same budget and settings.

Both run preset ``foraging-lrnn-changing-ribs-cma-me`` (a 20 x 20 archive over nest
alternation x in-order visits, 4 CMA-ES improvement emitters of 36, sigma0 0.1 of each
range, 1000 random genomes first, 3 episodes an evaluation, the reported genome chosen from
the 30 fittest elites on 20 held-out selection episodes): once as ``ribs_cma_me`` (pyribs),
once as ``cma_me`` with the same table and no re-scored elites. Each reported genome is then
scored on the reproduction's 20 test episodes of its seed's layout. Run it (the ``qd`` extra
brings pyribs)::

    .venv/bin/python examples/ribs_vs_own_cma_me.py --generations 1000 --seeds 0 1 2 --out runs/qd

Runs already finished in ``--out`` are read, not run again; a killed one resumes.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from evobrains.config import load_config
from evobrains.experiments.capi_doya_2005.levels import env_problem
from evobrains.experiments.capi_doya_2005.readings import alternation
from evobrains.runs import resume_run, run_experiment
from evobrains.seeding import held_out_seeds

PRESET = "foraging-lrnn-changing-ribs-cma-me"
# the project's CMA-ME with the ribs preset's table: the same archive, emitters and step
OWN = ['algorithm="cma_me"', "cma_me.bins=20", "cma_me.initial=1000", "cma_me.emitters=4",
       "cma_me.sigma0=0.1", "cma_me.reevaluate=0.0"]  # fmt: skip


def run_one(name: str, seed: int, generations: int, out: Path) -> dict:
    d = out / f"{name}-seed{seed}"
    extra = OWN if name == "cma_me" else []
    config = load_config(PRESET, [f"generations={generations}", *extra], seed=seed)
    if (d / "config.toml").is_file():
        if not (d / "best.json").is_file():
            resume_run(d, progress="quiet")
    else:
        run_experiment(config, d, progress="quiet")
    best = json.loads((d / "best.json").read_text())
    genome = np.array(best["genome"])
    problem = env_problem("changing", "lrnn", seed=seed)  # the reproduction's test world
    test = held_out_seeds(seed, 20)
    f, counts = problem.evaluate_visits(np.repeat(genome[None], 20, axis=0), test[:, None])
    return {"algorithm": name, "seed": seed, "test_fitness": float(f.mean()),
            "nest_alternation": alternation(counts), "selection_fitness": best["fitness"],
            "evaluations": best["evaluations"]}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=1000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--out", type=Path, default=Path("runs/qd-compare"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for seed in args.seeds:
        for name in ("ribs_cma_me", "cma_me"):
            rows.append(run_one(name, seed, args.generations, args.out))
            r = rows[-1]
            print(f"{name:12s} seed {seed}: test fitness {r['test_fitness']:.2f}, "
                  f"nest alternation {r['nest_alternation']:.2f}", flush=True)  # fmt: skip
    (args.out / "compare.json").write_text(json.dumps(rows, indent=1))
    for name in ("ribs_cma_me", "cma_me"):
        f = [r["test_fitness"] for r in rows if r["algorithm"] == name]
        print(f"{name:12s} mean test fitness {np.mean(f):.2f} over {len(f)} seeds")


if __name__ == "__main__":
    main()
