"""A toy "paper" for the resume and fault-injection tests: the shape of a real driver (runs
through ``run_jobs``, then a re-measurement, claims, a figure and report.html), seconds of work.

Registered by the tests as ``REPRODUCERS["toy"] = "toy_paper"`` (this folder on sys.path).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from evobrains import seeding
from evobrains.config import load_config
from evobrains.experiments.claims import Claim, write_claims
from evobrains.runs import RunDir, load_run_config, run_jobs
from evobrains.runs.atomic import atomic_write_json
from evobrains.tasks import build_problem

DEFAULT_SEEDS = QUICK_SEEDS = 2
ARMS = {
    "plain": ["function.noise_sd=0.3", "evaluation.episodes=2"],
    "noisy": ["function.noise_sd=1.0", "evaluation.episodes=2"],
}
BUDGET = ["population=30", "generations=60", "checkpoint_every=4", "checkpoint_min_s=0"]
QUICK = ["generations=30"]


def reproduce(
    out_dir: Path,
    *,
    seeds: int,
    seed_base: int,
    quick: bool,
    backend: str = "local",
    progress: bool = True,
    address: str = "",
    workers: int = 0,
) -> list[Claim]:
    seed_list = [seed_base + k for k in range(seeds)]
    over = [*BUDGET, *(QUICK if quick else [])]
    jobs = [
        (load_config("rastrigin-10", [*arm, *over], seed=s), out_dir / "runs" / f"{a}-seed{s}")
        for a, arm in ARMS.items()
        for s in seed_list
    ]
    atomic_write_json(out_dir / "reproduce.json", {"paper": "toy", "seeds": seed_list})
    run_jobs(jobs, backend=backend, progress=progress, address=address, workers=workers)
    return build_report(out_dir)


def build_report(out_dir: Path) -> list[Claim]:
    from evobrains.report import save_figure, write_html_report
    from evobrains.report.figures import plt

    out_dir = Path(out_dir)
    seeds = json.loads((out_dir / "reproduce.json").read_text())["seeds"]
    remeasured: dict[str, float] = {}
    for arm in ARMS:
        for s in seeds:
            rd = RunDir(out_dir / "runs" / f"{arm}-seed{s}")
            config = load_run_config(rd)
            problem = build_problem(config.problem_spec())
            genome = np.array(rd.best()["genome"], dtype=np.float64)[None, :]
            fit = problem.evaluate(genome, seeding.held_out_seeds(s, 5)[None, :])
            remeasured[rd.path.name] = float(np.mean(fit))
    atomic_write_json(out_dir / "remeasured.json", remeasured)
    means = {a: float(np.mean([remeasured[f"{a}-seed{s}"] for s in seeds])) for a in ARMS}
    claims = [
        Claim(
            "noise-costs-fitness",
            "the noisy arm re-measures worse than the plain one",
            means,
            means["noisy"] <= means["plain"],
        )
    ]
    write_claims(out_dir / "claims.json", claims)
    fig, ax = plt.subplots()
    ax.bar(list(means), list(means.values()))
    paths = save_figure(fig, out_dir / "figures", "means")
    write_html_report(
        out_dir / "report.html", "toy", [("figure", paths["png"], "Re-measured means.")]
    )
    return claims
