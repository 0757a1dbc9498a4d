"""The Ray backend on a Ray cluster started here: same numbers as local, lost nodes survived,
a killed driver or a lost cluster resumed to the same result.

One small cluster (a head without CPUs and two one-CPU worker nodes) serves the module, so
the whole file stays well under a few minutes on two cores.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

ray = pytest.importorskip("ray")
from ray.cluster_utils import Cluster  # noqa: E402

from evobrains import seeding  # noqa: E402
from evobrains.config import load_config, preset_names  # noqa: E402
from evobrains.evaluate.local import LocalEvaluator  # noqa: E402
from evobrains.evaluate.ray_backend import ClusterLost, RayEvaluator  # noqa: E402
from evobrains.runs import (  # noqa: E402
    resume_run,
    run_experiment,
    run_jobs,  # noqa: E402
)
from evobrains.tasks import build_problem  # noqa: E402

pytestmark = [pytest.mark.slow, pytest.mark.ci]

NOISY = ["function.noise_sd=0.5", "evaluation.episodes=3"]  # noise: the seeds matter
FORAGING = "foraging-lrnn-changing"


def metrics_without_wall(path):
    lines = (Path(path) / "metrics.csv").read_text().splitlines()
    return [",".join(line.split(",")[:-1]) for line in lines]


def best(path):
    return json.loads((Path(path) / "best.json").read_text())


def same_run(a, b):
    assert metrics_without_wall(a) == metrics_without_wall(b)
    assert best(a) == best(b)


def _node_args():
    # small object stores: the machine is shared, and a population is kilobytes
    return {"num_cpus": 1, "object_store_memory": 80 * 2**20}


@pytest.fixture(scope="module")
def cluster():
    c = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 0, "include_dashboard": False, "object_store_memory": 80 << 20},
    )
    for _ in range(2):
        c.add_node(**_node_args())
    c.wait_for_nodes()
    ray.init(address=c.address, log_to_driver=False)
    try:
        yield c
    finally:
        ray.shutdown()
        c.shutdown()


@pytest.fixture
def two_workers(cluster):
    """Two live one-CPU worker nodes (a test before may have removed one)."""
    for _ in range(2 - len(cluster.worker_nodes)):  # remove_node drops a node from the set
        cluster.add_node(**_node_args())
    cluster.wait_for_nodes()
    deadline = time.monotonic() + 30
    while ray.cluster_resources().get("CPU", 0) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    return cluster


def ray_config(preset, *extra, seed=5):
    return load_config(preset, [*extra, 'evaluation.backend="ray"'], seed=seed)


def test_evaluator_bit_identical_whatever_the_chunking(two_workers):
    c = ray_config("rastrigin-10", *NOISY)
    problem = build_problem(c.problem_spec())
    genomes = problem.layout.random(np.random.default_rng(0), 101)
    seeds = seeding.episode_seeds(5, 3, np.arange(101), 3)
    expected = LocalEvaluator(problem)(genomes, seeds)
    ev = RayEvaluator(c.problem_spec(), c.evaluation, problem)
    try:
        assert ev.workers == 2
        for chunk in (0, 1, 7, 100, 1000):
            ev.chunk_size = chunk
            out = ev(genomes, seeds)
            assert out.dtype == np.float64 and out.shape == (101, 3)
            assert np.array_equal(out, expected), chunk
        assert ev(genomes[:0], seeds[:0]).shape == (0, 3)
    finally:
        ev.close()


def test_problem_errors_surface_as_themselves(two_workers):
    c = ray_config("gaot-demo")
    problem = build_problem(c.problem_spec())
    ev = RayEvaluator(c.problem_spec(), c.evaluation, problem)
    try:
        bad = np.full((4, 1), np.nan)  # check_genomes rejects NaN on the worker
        with pytest.raises(Exception, match="(?i)nan"):
            ev(bad, np.zeros((4, 1), dtype=np.uint64))
    finally:
        ev.close()


@pytest.mark.parametrize(
    "preset,extra",
    [
        ("rastrigin-10", ["generations=3", "population=60", *NOISY]),
        ("gaot-demo", ["generations=4", *NOISY]),
        (FORAGING, ["generations=2", "population=16"]),
        (  # descriptors travel with fitness; the reported genome is chosen on selection episodes
            "foraging-lrnn-changing-strong",
            [
                "generations=2",
                "population=24",
                "map_elites.initial=24",
                "evaluation.episodes=1",
                "evaluation.select_top=4",
                "evaluation.select_episodes=2",
            ],
        ),  # fmt: skip
    ],
)
def test_run_on_ray_equals_local(two_workers, tmp_path, preset, extra):
    if preset not in preset_names():
        pytest.skip(f"{preset} not available yet")
    local = run_experiment(load_config(preset, extra, seed=5), tmp_path / "local", progress="quiet")
    on_ray = run_experiment(ray_config(preset, *extra), tmp_path / "ray", progress="quiet")
    same_run(local.run_dir, on_ray.run_dir)


def test_node_lost_during_evaluation(two_workers, tmp_path):
    # big, slow generations of small chunks, so that the node goes while chunks are out
    extra = ["generations=10", "population=400", "function.noise_sd=0.5", "evaluation.episodes=12"]
    c = ray_config("rastrigin-10", *extra, "evaluation.chunk_size=20")
    local = run_experiment(
        load_config("rastrigin-10", extra, seed=5),
        tmp_path / "local",
        progress="quiet",
    )
    victim = next(iter(two_workers.worker_nodes))
    seen = {}

    def remove_when_running():
        metrics = tmp_path / "ray" / "metrics.csv"
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if metrics.is_file() and len(metrics.read_text().splitlines()) >= 3:  # gen 2 done
                break
            time.sleep(0.01)
        seen["rows_at_removal"] = len(metrics.read_text().splitlines()) - 1
        two_workers.remove_node(victim)

    killer = threading.Thread(target=remove_when_running)
    killer.start()
    on_ray = run_experiment(c, tmp_path / "ray", progress="quiet")
    killer.join()
    assert seen["rows_at_removal"] < 10, "the node went after the run: nothing was tested"
    same_run(local.run_dir, on_ray.run_dir)


def test_evaluator_retries_lost_chunks_elsewhere(two_workers):
    c = ray_config("rastrigin-10", *NOISY, "evaluation.chunk_size=5")
    problem = build_problem(c.problem_spec())
    genomes = problem.layout.random(np.random.default_rng(1), 60)
    seeds = seeding.episode_seeds(5, 1, np.arange(60), 3)
    ev = RayEvaluator(c.problem_spec(), c.evaluation, problem)
    try:
        ev(genomes[:2], seeds[:2])  # both actors up
        ray.kill(ev._actors[0].handle, no_restart=True)  # a worker process dies
        out = ev(genomes, seeds)
        assert np.array_equal(out, LocalEvaluator(problem)(genomes, seeds))
        assert ev.stats["actors_lost"] >= 1
    finally:
        ev.close()


def _cli(*args):
    return [sys.executable, "-m", "evobrains.cli", *args]


RESUMABLE = [
    "--set",
    "generations=30",
    "--set",
    "population=300",
    "--set",
    "checkpoint_every=4",
    "--set",
    "checkpoint_min_s=0",
    "--set",
    "function.noise_sd=0.5",
    "--set",
    "evaluation.episodes=6",
]


def _wait_rows(path, rows, proc, timeout=90):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.is_file() and len(path.read_text().splitlines()) > rows:
            return
        if proc.poll() is not None:
            pytest.fail(f"driver ended early: {proc.communicate()}")
        time.sleep(0.02)
    pytest.fail("the driver made no progress")


def test_killed_driver_resumes_to_the_same_result(two_workers, tmp_path):
    out = tmp_path / "ray"
    cmd = _cli("run", "rastrigin-10", *RESUMABLE, "--seed", "5", "--out", str(out), "--quiet")
    cmd += ["--no-report", "--backend", "ray", "--address", two_workers.address]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _wait_rows(out / "metrics.csv", 6, proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate()
    assert proc.returncode == -signal.SIGKILL, "the run ended before it was killed"
    # the second half on Ray (in this process), the reference locally
    _resume_and_compare(out, tmp_path, "ray")


def _resume_and_compare(out, tmp_path, backend):
    resumed = resume_run(out, progress="quiet", backend=backend)
    local = load_config("rastrigin-10", [a for a in RESUMABLE if a != "--set"], seed=5)
    ref = run_experiment(local, tmp_path / "local", progress="quiet")
    assert resumed.generations == 30
    same_run(ref.run_dir, resumed.run_dir)


def test_lost_workers_stop_the_run_cleanly_and_it_resumes(two_workers, tmp_path):
    # every worker node goes (spot instances reclaimed, say); the head, with the driver, stays
    out = tmp_path / "ray"
    cmd = _cli("run", "rastrigin-10", *RESUMABLE, "--seed", "5", "--out", str(out), "--quiet")
    cmd += ["--no-report", "--backend", "ray", "--address", two_workers.address]
    cmd += ["--set", "evaluation.task_timeout_s=3"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_rows(out / "metrics.csv", 6, proc)
    for node in list(two_workers.worker_nodes):
        two_workers.remove_node(node)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 75, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("evobrains: error: ray: no worker could be started"), err
    assert "evobrains resume" in last
    assert json.loads((out / "run.json").read_text())["status"] == "stopped"
    _resume_and_compare(out, tmp_path, "local")


HOLDER = """
import sys
from ray.cluster_utils import Cluster
c = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False,
            "object_store_memory": 80 << 20})
print(c.address, flush=True)
sys.stdin.readline()
c.shutdown()
print("down", flush=True)
"""


def test_lost_cluster_stops_the_driver_and_the_run_resumes(tmp_path):
    # a cluster of its own, in another process, that disappears whole (head and driver's node)
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        address = holder.stdout.readline().strip()
        out = tmp_path / "ray"
        cmd = _cli("run", "rastrigin-10", *RESUMABLE, "--seed", "5", "--out", str(out))
        cmd += ["--quiet", "--no-report", "--backend", "ray", "--address", address]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _wait_rows(out / "metrics.csv", 6, proc)
        holder.stdin.write("\n")
        holder.stdin.flush()
        assert holder.stdout.readline().strip() == "down"
        _, err = proc.communicate(timeout=120)
    finally:
        holder.kill()
        holder.wait()
    # Either our clear stop (75), or Ray's own end of a driver whose node died (1: Ray
    # terminates a process whose object store is gone); never a Python traceback
    assert proc.returncode in (1, 75), err
    assert "Traceback" not in err
    _resume_and_compare(out, tmp_path, "local")


def test_run_jobs_on_ray_equals_local(two_workers, tmp_path):
    def jobs(root):
        out = []
        for seed in (1, 2):
            out.append(
                (load_config("gaot-demo", ["generations=5", *NOISY], seed=seed), root / f"g{seed}")
            )
        out.append(
            (
                load_config("rastrigin-10", ["generations=3", "population=40", *NOISY], seed=3),
                root / "r3",
            )
        )
        return out

    local = run_jobs(jobs(tmp_path / "local"), backend="local", progress=False)
    on_ray = run_jobs(jobs(tmp_path / "ray"), backend="ray", progress=False)
    assert [r.run_dir.name for r in on_ray] == ["g1", "g2", "r3"]
    for a, b in zip(local, on_ray):
        assert b.run_dir.parent == tmp_path / "ray"
        assert a.best_fitness == b.best_fitness and np.array_equal(a.best_genome, b.best_genome)
        same_run(a.run_dir, b.run_dir)
        assert not (b.run_dir / "report.html").exists()  # a job writes numbers, not figures
        assert sorted(p.name for p in a.run_dir.iterdir()) == sorted(
            p.name for p in b.run_dir.iterdir()
        )


def test_chunks_past_the_timeout_are_retried_then_given_up(two_workers):
    # one slow chunk (~1 s), a 0.2 s timeout, one retry allowed: killed, retried, given up
    over = ["function.noise_sd=0.5", "evaluation.episodes=20", "evaluation.chunk_size=4000"]
    c = ray_config(
        "rastrigin-10", *over, "evaluation.task_timeout_s=0.2", "evaluation.max_retries=1"
    )
    problem = build_problem(c.problem_spec())
    genomes = problem.layout.random(np.random.default_rng(2), 4000)
    seeds = seeding.episode_seeds(5, 1, np.arange(4000), 20)
    ev = RayEvaluator(c.problem_spec(), c.evaluation, problem)
    try:
        ray.get([a.ready_ref for a in ev._actors])  # both up: the retry needs no new worker
        with pytest.raises(ClusterLost, match=r"rows 0\.\.3999 were lost 2 times"):
            ev(genomes, seeds)
        assert ev.stats["actors_lost"] == 2
    finally:
        ev.close()
