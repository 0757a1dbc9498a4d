"""Arm runs (``task = "arm"``) as run directories: presets, exact resume, the CLI."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import kill_after_rows
from evobrains.active import ActiveLoop, ActiveParams, run_method
from evobrains.config import ArmConfig, load_config, preset_names
from evobrains.experiments.zhang_arm import driver
from evobrains.params import ConfigError
from evobrains.runs import (
    CheckpointError,
    RunStopped,
    load_active_result,
    load_checkpoint,
    resume_active,
    run_active,
    save_checkpoint,
)
from evobrains.runs.rundir import RunDir
from evobrains.worlds.arm import Arm

# A few rounds of each learner: the fair test's (online backprop) and the one as read (batch).
SMALL = ["active.budget=36", "active.max_epochs=40", "active.candidates=12", "checkpoint_every=3"]


def _cli(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "evobrains.cli", *args], capture_output=True, text=True, **kw
    )


def without_wall(path, name):
    """A run's file with its wall times left out (they are the only thing allowed to differ)."""
    path = Path(path) / name
    if name.endswith(".csv"):
        return [line.rsplit(",", 1)[0] for line in path.read_text().splitlines()]
    d = json.loads(path.read_text())
    d["summary"].pop("wall_s")
    return d


def final_state(path):
    arrays, meta = load_checkpoint(RunDir(path).checkpoint_path)
    meta.pop("wall_s")
    return {k: v.tolist() for k, v in arrays.items()}, meta


def same_run(a, b):
    for name in ("metrics.csv", "examples.csv", "result.json"):
        assert without_wall(a, name) == without_wall(b, name), name
    assert final_state(a) == final_state(b)
    assert (Path(a) / "config.toml").read_text() == (Path(b) / "config.toml").read_text()


@pytest.mark.parametrize("preset", ["zhang-arm-active", "zhang-arm-as-read-active"])
@pytest.mark.parametrize("stop", [2, 4])
def test_stopped_arm_run_resumes_to_the_same_files(tmp_path, preset, stop):
    config = load_config(preset, SMALL, seed=5)
    full = run_active(config, tmp_path / "full", progress="quiet")
    with pytest.raises(RunStopped, match=f"stopped after round {stop}"):
        run_active(config, tmp_path / "cut", progress="quiet", stop_after=stop)
    cut = tmp_path / "cut"
    assert not (cut / "result.json").exists() and RunDir(cut).info()["status"] == "stopped"
    assert len((cut / "metrics.csv").read_text().splitlines()) == stop + 2  # header + rounds
    again = resume_active(cut, progress="quiet")
    same_run(tmp_path / "full", cut)
    assert again.rounds == full.rounds and again.query_order == full.query_order
    # The run directory holds the one-call loop's result.
    one_call = run_method(
        config.run.method, 5, arm=Arm(config.arm), params=config.active, mlp=config.mlp
    )
    assert load_active_result(cut).rounds == one_call.rounds
    assert load_active_result(cut).examples == one_call.examples


def test_a_kill_after_rows_past_the_checkpoint_resumes_to_the_same_files(tmp_path):
    """A kill leaves rows after the last checkpoint (and maybe a torn one): a resume drops them
    and computes them again."""
    config = load_config("zhang-arm-passive", SMALL, seed=2)
    run_active(config, tmp_path / "full", progress="quiet")
    with pytest.raises(RunStopped):
        run_active(config, tmp_path / "cut", progress="quiet", stop_after=3)  # checkpointed
    cut = tmp_path / "cut"
    rows = (tmp_path / "full" / "metrics.csv").read_text().splitlines()
    with open(cut / "metrics.csv", "a") as fh:  # what a kill at round 5 would have left
        fh.write("\n".join(rows[5:7]) + "\n" + rows[7][:20])
    resume_active(cut, progress="quiet")
    same_run(tmp_path / "full", cut)


def test_a_loop_rebuilt_from_its_state_matches_one_never_stopped():
    p = ActiveParams(budget=20, batch=3, max_epochs=15, candidates=8, given=4)
    full = run_method("active-novelty", 7, params=p)
    loop = ActiveLoop("active-novelty", 7, params=p)
    for _ in range(3):
        loop.step()
    arrays, meta = loop.state()
    loop.step()  # a later round must not change the state already taken
    back = ActiveLoop.from_state(arrays, json.loads(json.dumps(meta)), params=p)
    assert len(back.rounds) == 3 and back.queue == []
    while not back.done:
        back.step()
    r = back.result()
    assert r.rounds == full.rounds and r.examples == full.examples
    assert r.query_order == full.query_order and r.teacher_calls == full.teacher_calls


def test_a_foreign_checkpoint_is_refused(tmp_path):
    config = load_config("zhang-arm-passive", SMALL, seed=2)
    with pytest.raises(RunStopped):
        run_active(config, tmp_path / "a", progress="quiet", stop_after=1)
    ck = RunDir(tmp_path / "a").checkpoint_path
    arrays, meta = load_checkpoint(ck)
    meta["loop"]["method"] = "pool"
    save_checkpoint(ck, arrays, meta)
    with pytest.raises(CheckpointError, match="made by method 'pool'"):
        resume_active(tmp_path / "a", progress="quiet")


# -- presets -----------------------------------------------------------------------------------
def test_a_preset_per_method_of_the_fair_study_with_the_drivers_settings():
    cfg = driver.settings(False, "fair")
    for name, spec in driver.methods("fair").items():
        preset = f"zhang-arm-{name}"
        assert preset in preset_names(), preset
        loaded = load_config(preset, seed=3)
        assert isinstance(loaded, ArmConfig) and loaded.run.description
        ran = driver._job_config(name, 3, cfg, False, spec, "fair")
        assert (
            loaded.with_run(description="").to_dict() == ran.with_run(description="").to_dict()
        ), preset


@pytest.mark.parametrize(
    "override, message",
    [
        ("active.budgt=3", "active.budgt: unknown key (did you mean 'budget'?)"),
        ("population=50", "population: unknown key"),
        ("gaot.elite=1", "gaot: unknown table; allowed tables for task 'arm': arm, active, mlp"),
        ("method=smart", "method: got 'smart'; allowed: one of 'active'"),
        ("active.budget=5000", "active.budget: got 5000; allowed: at most 1000"),
        ("active.start=[0,0,10]", "active.start: got [0, 0, 10]; allowed: each in 0..9"),
        ("mlp.hidden=0", "mlp.hidden: got 0"),
    ],
)
def test_bad_keys_are_one_line_errors(override, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        load_config("zhang-arm-active", [override])


def test_cli_refuses_a_bad_key_with_exit_2_and_writes_nothing(tmp_path):
    out = tmp_path / "r"
    r = _cli("run", "zhang-arm-passive", "--set", "active.budgt=3", "--out", str(out))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "active.budgt: unknown key" in r.stderr
    assert not out.exists()


def test_cli_runs_resumes_and_reports_an_arm_run(tmp_path):
    out = tmp_path / "passive"
    args = ["run", "zhang-arm-passive", "--seed", "3", "--set", "active.budget=11"]
    r = _cli(*args, "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "passive: hand error" in r.stdout and "11 examples" in r.stdout
    text = (out / "config.toml").read_text()
    assert 'task = "arm"' in text and 'method = "passive"' in text and "[mlp]" in text
    assert len((out / "metrics.csv").read_text().splitlines()) == 1 + 3  # rounds: 1, 6, 11
    assert (out / "figures" / "learning_curves.png").stat().st_size > 1000
    assert "data:image/png;base64" in (out / "report.html").read_text()
    before = (out / "result.json").read_bytes()
    r = _cli("resume", str(out), "--quiet")  # finished: read back, nothing recomputed
    assert r.returncode == 0, r.stderr
    assert (out / "result.json").read_bytes() == before
    r = _cli("resume", str(out), "--backend", "ray")
    assert r.returncode == 2 and "allowed: none for an arm run" in r.stderr
    r = _cli("report", str(out))
    assert r.returncode == 0 and r.stdout.strip().endswith("report.html")


def test_sigkill_then_resume_equals_uninterrupted(tmp_path):
    args = ["run", "zhang-arm-active", "--seed", "1", "--quiet", "--no-report"]
    args += ["--set", "active.budget=150", "--set", "checkpoint_every=4"]
    full = tmp_path / "full"
    assert _cli(*args, "--out", str(full)).returncode == 0
    killed = tmp_path / "killed"
    kill_at = int(np.random.default_rng(12).integers(6, 24))
    proc = subprocess.Popen(
        [sys.executable, "-m", "evobrains.cli", *args, "--out", str(killed)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    assert kill_after_rows(proc, killed, kill_at), "the run finished before it could be killed"
    assert not (killed / "result.json").exists()
    r = _cli("resume", str(killed), "--quiet")
    assert r.returncode == 0, r.stderr
    same_run(full, killed)


def test_a_stop_asked_from_outside_stops_after_the_round(tmp_path, monkeypatch):
    """What a pool process's SIGINT asks (runs.stopping): the round in progress ends, the run
    is checkpointed and marked stopped, and its resume gives the uninterrupted run."""
    from evobrains.runs import stopping

    config = load_config("zhang-arm-passive", SMALL, seed=2)
    run_active(config, tmp_path / "full", progress="quiet")
    monkeypatch.setattr(stopping, "_asked", True)
    with pytest.raises(RunStopped, match="interrupted"):
        run_active(config, tmp_path / "cut", progress="quiet")
    assert json.loads((tmp_path / "cut" / "run.json").read_text())["status"] == "stopped"
    assert len((tmp_path / "cut" / "metrics.csv").read_text().splitlines()) == 2  # one round
    monkeypatch.setattr(stopping, "_asked", False)
    resume_active(tmp_path / "cut", progress="quiet")
    same_run(tmp_path / "full", tmp_path / "cut")
