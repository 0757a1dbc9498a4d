"""Evaluations per second of the Ray backend against its worker count, next to the local one.

    .venv/bin/python benchmarks/ray_scaling.py [--quick] [--json] [--preset P] [--population N]
                                               [--episodes K] [--reps R] [--workers 1,2]
                                               [--runs M --generations G]

Measured in one process, one after another, so that the ratios hold even on a machine that
others share: the local backend with 1 thread and with all threads, then a private local Ray
instance with 1, 2, ... workers (one CPU each). Each backend is warmed with one call, then
timed over ``reps`` calls, each with a new generation's episode seeds (as in a run).

With ``--runs M``, also M whole runs (seeds 0..M-1) through ``run_jobs``: one after another
locally, then side by side as Ray tasks (what ``reproduce --backend ray`` does).

Also measured: the Ray backend's fixed cost per generation (a trivial problem: the 1-D GAOT
demo without noise, so the time is all transport and scheduling) and Ray's start-up. From
these, the model of where Ray pays on a cluster (see docs/performance.md (Ray section)):

    t_local(T) = c * N * K * S / T          (one machine, T cores)
    t_ray(W)   = o + c * N * K * S / W      (W workers on the cluster)

with ``c`` the seconds per episode-step measured here on one core, ``o`` the overhead per
generation, N population, K episodes, S steps per episode. Ray wins when
``N * K * S > o / (c * (1/T - 1/W))``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from evobrains import seeding
from evobrains.config import load_config
from evobrains.evaluate.local import LocalEvaluator
from evobrains.evaluate.ray_backend import RayEvaluator
from evobrains.tasks import build_problem


def steps_per_episode(config) -> int:
    world = config.sections.get("world")
    if world is not None and hasattr(world, "lifetime") and hasattr(world, "control_period"):
        return int(round(world.lifetime / world.control_period))
    return 1  # a test function: one "step"


def time_calls(evaluator, genomes, n_episodes, reps, seed=5) -> float:
    """Mean seconds per call after one warm-up call; seeds change per call as in a run."""
    ids = np.arange(len(genomes))
    evaluator(genomes, seeding.episode_seeds(seed, 0, ids, n_episodes))
    t0 = time.perf_counter()
    for gen in range(1, reps + 1):
        evaluator(genomes, seeding.episode_seeds(seed, gen, ids, n_episodes))
    return (time.perf_counter() - t0) / reps


def ray_evaluator(config, workers):
    ev = config.evaluation.replace(backend="ray", workers=workers, address="")
    t0 = time.perf_counter()
    r = RayEvaluator(config.problem_spec(), ev, build_problem(config.problem_spec()))
    r(
        np.asarray(r.problem.layout.random(np.random.default_rng(0), workers)),
        np.zeros((workers, 1), dtype=np.uint64),
    )
    return r, time.perf_counter() - t0


def measure(args) -> dict:
    over = [f"population={args.population}", f"evaluation.episodes={args.episodes}"]
    config = load_config(args.preset, over, seed=5)
    problem = build_problem(config.problem_spec())
    genomes = problem.layout.random(np.random.default_rng(1), args.population)
    n, k, s = args.population, args.episodes, steps_per_episode(config)
    trivial = load_config("gaot-demo", [f"population={args.population}"], seed=5)
    trivial_problem = build_problem(trivial.problem_spec())
    trivial_genomes = trivial_problem.layout.random(np.random.default_rng(1), args.population)

    rows = []
    for threads in (1, 0):
        t = time_calls(LocalEvaluator(problem, threads=threads), genomes, k, args.reps)
        t0 = time_calls(
            LocalEvaluator(trivial_problem, threads=threads), trivial_genomes, 1, args.reps
        )
        rows.append(
            {
                "backend": "local",
                "workers": threads or os.cpu_count(),
                "s_per_gen": t,
                "trivial_s_per_gen": t0,
            }
        )
    for w in args.workers:
        r, startup = ray_evaluator(config, w)
        try:
            t = time_calls(r, genomes, k, args.reps)
        finally:
            r.close()
        r0, _ = ray_evaluator(trivial, w)
        try:
            t0 = time_calls(r0, trivial_genomes, 1, args.reps)
        finally:
            r0.close()
        rows.append(
            {
                "backend": "ray",
                "workers": w,
                "s_per_gen": t,
                "trivial_s_per_gen": t0,
                "startup_s": startup,
            }
        )
    local1 = rows[0]["s_per_gen"]
    for row in rows:
        row["evals_per_s"] = n * k / row["s_per_gen"]
        row["speedup_vs_local_1"] = local1 / row["s_per_gen"]
    c = local1 / (n * k * s)  # seconds per episode-step on one core
    ray_rows = [r for r in rows if r["backend"] == "ray"]
    overhead = float(
        np.median([r["trivial_s_per_gen"] - rows[0]["trivial_s_per_gen"] for r in ray_rows])
    )
    model = []
    for cores in (2, 16):
        for workers in (16, 64, 256):
            if workers <= cores:
                continue
            work = overhead / (c * (1 / cores - 1 / workers))
            model.append({"machine_cores": cores, "ray_workers": workers, "break_even_NKS": work})
    return {
        "preset": args.preset,
        "population": n,
        "episodes": k,
        "steps_per_episode": s,
        "reps": args.reps,
        "cpus": os.cpu_count(),
        "seconds_per_episode_step_1core": c,
        "ray_overhead_s_per_gen": overhead,
        "rows": rows,
        "model": model,
    }


def measure_runs(args) -> dict:
    """Whole runs side by side (run_jobs, as reproduce does) against one after another."""
    import tempfile
    from pathlib import Path

    from evobrains.evaluate.ray_backend import connect, import_ray
    from evobrains.runs import run_jobs

    root = Path(tempfile.mkdtemp(prefix="evobrains-bench-"))
    over = [f"population={args.population}", f"generations={args.generations}"]

    def jobs(tag):
        return [
            (load_config(args.preset, over, seed=s), root / tag / f"s{s}") for s in range(args.runs)
        ]

    t0 = time.perf_counter()
    run_jobs(jobs("local"), backend="local", progress=False)
    local = time.perf_counter() - t0
    ray = import_ray()
    t0 = time.perf_counter()
    connect("", max(args.workers))
    startup = time.perf_counter() - t0
    try:
        t0 = time.perf_counter()
        run_jobs(jobs("ray"), backend="ray", progress=False)
        on_ray = time.perf_counter() - t0
    finally:
        ray.shutdown()
    return {
        "runs": args.runs,
        "generations": args.generations,
        "population": args.population,
        "ray_workers": max(args.workers),
        "local_sequential_s": local,
        "ray_s": on_ray,
        "ray_startup_s": startup,
    }


def table(result: dict) -> str:
    lines = [
        f"{result['preset']}: N={result['population']} K={result['episodes']} "
        f"S={result['steps_per_episode']}, {result['reps']} generations timed, "
        f"{result['cpus']} CPUs",
        "| backend | workers | s/gen | evals/s | vs local 1 | trivial s/gen | start-up s |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in result["rows"]:
        lines.append(
            f"| {r['backend']} | {r['workers']} | {r['s_per_gen']:.4f} | {r['evals_per_s']:.0f} | "
            f"{r['speedup_vs_local_1']:.2f} | {r['trivial_s_per_gen']:.4f} | "
            f"{r.get('startup_s', float('nan')):.1f} |"
        )
    lines.append(
        f"c = {result['seconds_per_episode_step_1core']:.3g} s per episode-step (1 core); "
        f"Ray overhead o = {result['ray_overhead_s_per_gen'] * 1e3:.1f} ms per generation"
    )
    for m in result["model"]:
        lines.append(
            f"  Ray with {m['ray_workers']} workers beats one {m['machine_cores']}-core machine "
            f"when N*K*S > {m['break_even_NKS']:.3g}"
        )
    if "jobs" in result:
        j = result["jobs"]
        lines.append(
            f"{j['runs']} whole runs (N={j['population']}, {j['generations']} generations): "
            f"{j['local_sequential_s']:.2f} s one after another, {j['ray_s']:.2f} s as Ray tasks "
            f"on {j['ray_workers']} workers (+{j['ray_startup_s']:.1f} s Ray start-up)"
        )
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--preset", default="foraging-lrnn-changing")
    p.add_argument("--population", type=int, default=500)
    p.add_argument("--episodes", type=int, default=2)
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--workers", default="1,2")
    p.add_argument("--quick", action="store_true", help="population 100, 1 episode, 3 reps")
    p.add_argument("--runs", type=int, default=0, help="also time this many whole runs")
    p.add_argument("--generations", type=int, default=10, help="generations of those runs")
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    args.workers = [int(w) for w in args.workers.split(",")]
    if args.quick:
        args.population, args.episodes, args.reps = 100, 1, 3
    result = measure(args)
    if args.runs:
        result["jobs"] = measure_runs(args)
    print(json.dumps(result) if args.json else table(result))


if __name__ == "__main__":
    main()
