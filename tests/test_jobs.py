"""run_jobs with the local backend, and the Ray backend's errors without Ray installed.

(run_jobs on Ray is in test_ray.py, which shares one Ray cluster.)
"""

import json
import sys
from pathlib import Path

import pytest

from evobrains.config import load_config
from evobrains.evaluate import make_evaluator
from evobrains.params import ConfigError
from evobrains.runs import RunStopped, run_experiment, run_jobs
from evobrains.tasks import build_problem

NOISY = ["generations=4", "function.noise_sd=0.5", "evaluation.episodes=2"]


def metrics_without_wall(path):
    lines = (Path(path) / "metrics.csv").read_text().splitlines()
    return [",".join(line.split(",")[:-1]) for line in lines]


def best(path):
    return json.loads((Path(path) / "best.json").read_text())


def job(tmp_path, seed, name=None):
    return load_config("gaot-demo", NOISY, seed=seed), tmp_path / (name or f"s{seed}")


def test_local_jobs_are_ordinary_runs(tmp_path):
    results = run_jobs([job(tmp_path, 1), job(tmp_path, 2)], backend="local", progress=False)
    assert [r.run_dir.name for r in results] == ["s1", "s2"]
    for seed, r in zip((1, 2), results):
        ref = run_experiment(
            load_config("gaot-demo", NOISY, seed=seed), tmp_path / f"ref{seed}", progress="quiet"
        )
        assert metrics_without_wall(r.run_dir) == metrics_without_wall(ref.run_dir)
        assert best(r.run_dir) == best(ref.run_dir)
        assert r.best_fitness == ref.best_fitness


def test_worker_processes_give_the_files_of_one_process(tmp_path):
    jobs = [job(tmp_path / "par", s) for s in (1, 2, 3)]
    run_jobs(jobs, backend="local", progress=False, workers=2)  # three runs, two processes
    run_jobs([job(tmp_path / "seq", s) for s in (1, 2, 3)], backend="local", progress=False,
             workers=1)  # fmt: skip
    for s in (1, 2, 3):
        par, seq = tmp_path / "par" / f"s{s}", tmp_path / "seq" / f"s{s}"
        assert metrics_without_wall(par) == metrics_without_wall(seq)
        assert best(par) == best(seq)


def test_finished_jobs_are_kept_and_stopped_ones_resumed(tmp_path):
    config, path = job(tmp_path, 3)
    ref = run_experiment(config, tmp_path / "ref", progress="quiet")
    with pytest.raises(RunStopped):
        run_experiment(config, path, progress="quiet", stop_after=2)
    done_cfg, done_path = job(tmp_path, 4)
    run_jobs([(done_cfg, done_path)], backend="local", progress=False)
    stamp = (done_path / "metrics.csv").stat().st_mtime_ns
    results = run_jobs([(config, path), (done_cfg, done_path)], backend="local", progress=False)
    assert metrics_without_wall(results[0].run_dir) == metrics_without_wall(ref.run_dir)
    assert best(results[0].run_dir) == best(ref.run_dir)
    assert (done_path / "metrics.csv").stat().st_mtime_ns == stamp  # not run again
    assert results[1].best_fitness == best(done_path)["fitness"]


def test_a_stop_asked_from_outside_stops_after_the_generation(tmp_path, monkeypatch):
    """What a pool process's SIGINT asks (runs.stopping): the generation in progress ends,
    the run is checkpointed and marked stopped, its resume gives the uninterrupted run; and
    a pool process asked to stop starts no job."""
    from evobrains.runs import jobs, stopping

    config, path = job(tmp_path, 5)
    ref = run_experiment(config, tmp_path / "ref", progress="quiet")
    monkeypatch.setattr(stopping, "_asked", True)
    with pytest.raises(RunStopped, match="interrupted"):
        run_experiment(config, path, progress="quiet")
    assert json.loads((path / "run.json").read_text())["status"] == "stopped"
    assert len((path / "metrics.csv").read_text().splitlines()) == 2  # one generation
    with pytest.raises(RunStopped, match="s6: not started"):
        jobs._local_job(job(tmp_path, 6)[0].to_toml(), "gaot-demo", str(tmp_path / "s6"))
    assert not (tmp_path / "s6").exists()
    monkeypatch.setattr(stopping, "_asked", False)
    results = run_jobs([(config, path)], backend="local", progress=False)
    assert metrics_without_wall(results[0].run_dir) == metrics_without_wall(ref.run_dir)
    assert best(results[0].run_dir) == best(ref.run_dir)


def test_bad_jobs_are_one_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="backend: got 'dask'"):
        run_jobs([job(tmp_path, 1)], backend="dask", progress=False)
    with pytest.raises(ConfigError, match="for two jobs"):
        run_jobs([job(tmp_path, 1), job(tmp_path, 2, name="s1")], backend="local", progress=False)
    run_jobs([job(tmp_path, 1)], backend="local", progress=False)
    with pytest.raises(ConfigError, match="another config"):
        run_jobs([job(tmp_path, 9, name="s1")], backend="local", progress=False)


def test_ray_backend_without_ray_says_how_to_install(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    message = r"backend 'ray' needs the extra: pip install 'evobrains\[ray\]'"
    config = load_config("gaot-demo", ['evaluation.backend="ray"'])
    with pytest.raises(ConfigError, match=message):
        make_evaluator(
            config.problem_spec(), config.evaluation, build_problem(config.problem_spec())
        )
    with pytest.raises(ConfigError, match=message):
        run_jobs([job(tmp_path, 1)], backend="ray", progress=False)


def test_cli_without_ray_is_one_line(monkeypatch, tmp_path, capsys):
    from evobrains.cli import main

    monkeypatch.setitem(sys.modules, "ray", None)
    rc = main(["run", "gaot-demo", "--backend", "ray", "--out", str(tmp_path / "d"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert "pip install 'evobrains[ray]'" in err[0]
    assert not (tmp_path / "d").exists()  # nothing half-written


def _children(pid):
    """Live (not zombie) pool workers whose parent is ``pid``, from /proc."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmd = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z" and b"spawn_main" in cmd:
            out.append(int(stat.parent.name))
    return out


def _alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _long_pool(tmp_path, seeds, main, **popen):
    """A command running ``gaot-demo`` runs of ``seeds`` (long ones) in a pool of two, its
    ``main`` the body of the ``__main__`` block; returns it and its two workers, started."""
    import subprocess
    import time

    script = (
        "import sys\n"
        "from pathlib import Path\n"
        "from evobrains.config import load_config\n"
        "from evobrains.runs import RunStopped, run_jobs\n"
        f"out = Path({str(tmp_path)!r})\n"
        "jobs = [(load_config('gaot-demo', ['generations=100000'], seed=s), out / f's{s}')\n"
        f"        for s in {tuple(seeds)!r}]\n"
        "if __name__ == '__main__':\n" + main
    )
    (tmp_path / "long.py").write_text(script)
    proc = subprocess.Popen([sys.executable, str(tmp_path / "long.py")], **popen)
    deadline = time.time() + 120
    workers = []
    while time.time() < deadline and len(workers) < 2:
        time.sleep(0.2)
        workers = _children(proc.pid)
    if len(workers) < 2:
        proc.kill()
        pytest.fail("the pool's two workers did not start")
    return proc, workers


def _workers_gone(workers, within_s=20.0):
    import time

    deadline = time.time() + within_s
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.2)
    return not any(_alive(w) for w in workers)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_workers_leave_when_the_command_is_killed(tmp_path):
    import time

    main = "    run_jobs(jobs, backend='local', progress=False, workers=2)\n"
    proc, workers = _long_pool(tmp_path, (1, 2), main)
    try:
        deadline = time.time() + 120
        while not list(tmp_path.rglob("metrics.csv")) and time.time() < deadline:
            time.sleep(0.2)  # they are running jobs now
        proc.kill()
        proc.wait()
        assert _workers_gone(workers), "workers outlived the killed command"
    finally:
        if proc.poll() is None:
            proc.kill()


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize("to", ["group", "command"])
def test_ctrl_c_stops_the_pool_and_starts_no_queued_run(tmp_path, to):
    """A Ctrl-C (SIGINT to the process group, as a terminal sends it; or to the command
    alone) stops the running runs at a checkpoint, and the run the pool had queued ahead
    never starts: the command ends at once, not after that run, and no worker prints a
    traceback or outlives it."""
    import os
    import signal
    import subprocess
    import time

    main = (
        "    try:\n"
        "        run_jobs(jobs, backend='local', progress=False, workers=2)\n"
        "    except (RunStopped, KeyboardInterrupt) as e:\n"
        "        print('stopped:', type(e).__name__, file=sys.stderr)\n"
        "        sys.exit(130)\n"
    )
    proc, workers = _long_pool(tmp_path, (1, 2, 3, 4), main, start_new_session=True,
                               stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        deadline = time.time() + 120
        first = [tmp_path / f"s{s}" / "checkpoint" / "state.npz" for s in (1, 2)]
        while not all(c.exists() for c in first) and time.time() < deadline:
            time.sleep(0.2)  # both are inside their generations, past a checkpoint
        if to == "group":
            os.killpg(proc.pid, signal.SIGINT)
        else:
            os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130, err
        assert "Traceback" not in err, err
        for s in (1, 2):  # stopped, with a checkpoint to resume from
            info = json.loads((tmp_path / f"s{s}" / "run.json").read_text())
            assert info["status"] == "stopped"
        for s in (3, 4):  # the queued run and the one behind it: never started
            assert not (tmp_path / f"s{s}" / "config.toml").exists()
        assert _workers_gone(workers), "workers outlived the stopped command"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
