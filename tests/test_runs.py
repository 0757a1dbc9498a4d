import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import kill_after_rows
from evobrains.config import load_config
from evobrains.runs import (
    CheckpointError,
    RunStopped,
    load_checkpoint,
    resume_run,
    run_experiment,
    save_checkpoint,
)
from evobrains.runs.rundir import RunDir


def metrics_without_wall(path):
    lines = (Path(path) / "metrics.csv").read_text().splitlines()
    return [",".join(line.split(",")[:-1]) for line in lines]


def best(path):
    return json.loads((Path(path) / "best.json").read_text())


def cfg(*extra, seed=1):
    return load_config(
        "rastrigin-10",
        ["generations=40", "population=60", "checkpoint_every=3", "checkpoint_min_s=0", *extra],
        seed=seed,
    )


def test_same_seed_same_run(tmp_path):
    a = run_experiment(cfg(), tmp_path / "a", progress="quiet")
    b = run_experiment(cfg(), tmp_path / "b", progress="quiet")
    assert metrics_without_wall(a.run_dir) == metrics_without_wall(b.run_dir)
    assert best(a.run_dir) == best(b.run_dir)
    c = run_experiment(cfg(seed=2), tmp_path / "c", progress="quiet")
    assert metrics_without_wall(a.run_dir) != metrics_without_wall(c.run_dir)


def test_checkpoints_are_at_least_checkpoint_min_s_apart(tmp_path, monkeypatch):
    """checkpoint_every=3 over 40 generations: 13 multiples and the last; with an hour
    between checkpoints only the first multiple and the last are written. What is written
    at the end and every result are the same either way."""
    from evobrains.runs import runner

    saved = []
    real = runner.save_checkpoint

    def counting(path, arrays, meta):
        saved.append(path)
        return real(path, arrays, meta)

    monkeypatch.setattr(runner, "save_checkpoint", counting)
    every = run_experiment(cfg(), tmp_path / "every", progress="quiet")
    n_every, saved[:] = len(saved), []
    hourly = run_experiment(cfg("checkpoint_min_s=3600"), tmp_path / "hourly", progress="quiet")
    assert n_every == 14 and len(saved) == 2
    assert metrics_without_wall(every.run_dir) == metrics_without_wall(hourly.run_dir)
    assert best(every.run_dir) == best(hourly.run_dir)
    a, _ = load_checkpoint(Path(every.run_dir) / "checkpoint" / "state.npz")
    b, _ = load_checkpoint(Path(hourly.run_dir) / "checkpoint" / "state.npz")
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_run_directory_contents(tmp_path):
    r = run_experiment(load_config("gaot-demo", seed=1), tmp_path / "d", progress="quiet")
    d = r.run_dir
    header = (d / "metrics.csv").read_text().splitlines()[0]
    assert header == "generation,evaluations,best,mean,std,wall_s"
    for f in ("config.toml", "best.json", "checkpoint/state.npz", "run.json"):
        assert (d / f).is_file(), f
    assert not (d / "report.html").exists()  # the CLI builds it: evobrains report DIR
    b = best(d)
    assert abs(b["genome"][0] - 7.8567) < 1e-2
    # the resolved config re-runs to the same result
    again = run_experiment(load_config(d / "config.toml"), tmp_path / "e", progress="quiet")
    assert best(again.run_dir)["fitness"] == b["fitness"]


@pytest.mark.parametrize("stop", [1, 2, 7, 16, 39])
def test_resume_after_stop_equals_uninterrupted(tmp_path, stop):
    extra = ["function.noise_sd=0.5", "evaluation.episodes=2"]  # noisy: seeds matter
    full = run_experiment(cfg(*extra), tmp_path / "full", progress="quiet")
    with pytest.raises(RunStopped):
        run_experiment(cfg(*extra), tmp_path / "part", progress="quiet", stop_after=stop)
    resumed = resume_run(tmp_path / "part", progress="quiet")
    assert metrics_without_wall(full.run_dir) == metrics_without_wall(resumed.run_dir)
    assert best(full.run_dir) == best(resumed.run_dir)


def test_resume_of_steady_state(tmp_path):
    over = ['algorithm="steady_state"', "population=40", "generations=30"]
    c = load_config("rastrigin-10", [*over, "checkpoint_every=4", "checkpoint_min_s=0"], seed=3)
    full = run_experiment(c, tmp_path / "full", progress="quiet")
    with pytest.raises(RunStopped):
        run_experiment(c, tmp_path / "part", progress="quiet", stop_after=13)
    resume_run(tmp_path / "part", progress="quiet")
    assert metrics_without_wall(full.run_dir) == metrics_without_wall(tmp_path / "part")
    assert best(full.run_dir) == best(tmp_path / "part")


def _cli(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "evobrains.cli", *args], capture_output=True, text=True, **kw
    )


def test_sigkill_then_resume_equals_uninterrupted(tmp_path):
    args = [
        "run",
        "rastrigin-10",
        "--seed",
        "4",
        "--quiet",
        "--no-report",
        "--set",
        "generations=500",
        "--set",
        "population=100",
        "--set",
        "checkpoint_every=7",
        "--set",
        "checkpoint_min_s=0",
        "--set",
        "function.noise_sd=0.2",
    ]
    full = tmp_path / "full"
    assert _cli(*args, "--out", str(full)).returncode == 0
    killed = tmp_path / "killed"
    kill_at = int(np.random.default_rng(2026).integers(30, 300))
    proc = subprocess.Popen(
        [sys.executable, "-m", "evobrains.cli", *args, "--out", str(killed)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    assert kill_after_rows(proc, killed, kill_at), "the run finished before it could be killed"
    assert not (killed / "best.json").exists()
    r = _cli("resume", str(killed), "--quiet")
    assert r.returncode == 0, r.stderr
    assert metrics_without_wall(full) == metrics_without_wall(killed)
    assert best(full) == best(killed)


# -- corrupt, truncated and foreign checkpoints --------------------------------------------


@pytest.fixture
def stopped_run(tmp_path):
    with pytest.raises(RunStopped):
        run_experiment(cfg(), tmp_path / "r", progress="quiet", stop_after=6)
    return tmp_path / "r"


def _damage_and_expect(run, damage, message):
    ck = RunDir(run).checkpoint_path
    damage(ck)
    before = {p: p.read_bytes() for p in Path(run).rglob("*") if p.is_file()}
    with pytest.raises(CheckpointError, match=message):
        resume_run(run, progress="quiet")
    after = {p: p.read_bytes() for p in Path(run).rglob("*") if p.is_file()}
    assert before == after  # nothing overwritten
    r = _cli("resume", str(run))
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "Traceback" not in r.stderr
    assert "checkpoint" in r.stderr


def test_truncated_checkpoint(stopped_run):
    _damage_and_expect(
        stopped_run, lambda p: p.write_bytes(p.read_bytes()[:200]), "unreadable or truncated"
    )


def test_corrupt_checkpoint(stopped_run):
    def flip(p):
        arrays, meta = load_checkpoint(p)
        data = bytearray(p.read_bytes())
        # flip one byte inside the population array's data, keep the zip structure valid
        raw = np.ascontiguousarray(arrays["population"]).tobytes()
        at = bytes(data).find(raw[:64]) + 10
        data[at] ^= 0xFF
        p.write_bytes(bytes(data))

    _damage_and_expect(stopped_run, flip, "checksum mismatch|unreadable")


def test_foreign_checkpoint(stopped_run):
    def foreign(p):
        np.savez(p, population=np.zeros((3, 3)))
        os.replace(str(p) + ".npz", p) if Path(str(p) + ".npz").exists() else None

    _damage_and_expect(stopped_run, foreign, "not an evobrains checkpoint")


def test_checkpoint_of_another_seed(stopped_run, tmp_path):
    ck = RunDir(stopped_run).checkpoint_path
    arrays, meta = load_checkpoint(ck)
    meta["seed"] = 999
    save_checkpoint(ck, arrays, meta)
    with pytest.raises(CheckpointError, match="seed 999"):
        resume_run(stopped_run, progress="quiet")


def test_checkpoint_roundtrip_and_version(tmp_path):
    p = tmp_path / "c.npz"
    save_checkpoint(p, {"a": np.arange(5.0)}, {"x": 1})
    arrays, meta = load_checkpoint(p)
    assert meta == {"x": 1} and np.array_equal(arrays["a"], np.arange(5.0))
    with np.load(p, allow_pickle=False) as z:
        header = json.loads(bytes(z["__meta__"]).decode())
    header["version"] = 99
    raw = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(tmp_path / "v.npz", a=np.arange(5.0), __meta__=raw)
    with pytest.raises(CheckpointError, match="format version 99"):
        load_checkpoint(tmp_path / "v.npz")


def test_is_finished_needs_status_and_result(tmp_path):
    # One reading of "finished" for jobs, arm runs and the archive: run.json says so and the
    # result it announces is there; anything else is resumed from its checkpoint.
    rd = RunDir.create(tmp_path / "r", "[run]\n")
    assert not rd.is_finished()
    rd.write_info({"status": "finished"})
    assert not rd.is_finished()  # best.json missing: written before run.json, so not done
    rd.write_best({"fitness": 1.0})
    assert rd.is_finished()
    assert not rd.is_finished("result.json")
    rd.write_info({"status": "running"})
    assert not rd.is_finished()
    rd.info_path.write_text("{not json", encoding="utf-8")
    assert not rd.is_finished()
    rd.info_path.write_text('["finished"]', encoding="utf-8")
    assert not rd.is_finished()
