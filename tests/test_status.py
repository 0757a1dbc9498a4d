"""evobrains status: each run's state and progress, read from its files, and the time left."""

import json
import subprocess
import sys

import pytest

from evobrains.config import load_config
from evobrains.experiments import status as st
from evobrains.params import ConfigError
from evobrains.runs import RunStopped, run_experiment
from evobrains.runs.lock import DirectoryLock

GENS = ["generations=6", "evaluation.episodes=1"]


def config(seed):
    return load_config("gaot-demo", GENS, seed=seed)


def stopped(path, seed=2, after=2):
    with pytest.raises(RunStopped):
        run_experiment(config(seed), path, progress="quiet", stop_after=after)


def rows(s):
    return {r["path"]: r for r in s["runs"]}


def test_finished_stopped_and_running_runs(tmp_path):
    run_experiment(config(1), tmp_path / "a", progress="quiet")
    stopped(tmp_path / "b")
    s = st.status(tmp_path)
    r = rows(s)
    assert r["a"]["state"] == "finished" and r["a"]["done"] == r["a"]["total"] == 6
    assert r["b"]["state"] == "stopped" and (r["b"]["done"], r["b"]["total"]) == (2, 6)
    assert r["b"]["unit"] == "generations" and r["b"]["kind"] == r["a"]["kind"]
    # its own pace: the wall time of its 2 generations, for the 4 left
    assert r["b"]["left_s"] == pytest.approx(r["b"]["wall_s"] / 2 * 4)
    assert s["counts"] == {"finished": 1, "running": 0, "stopped": 1, "new": 0}
    assert s["left_s"] == pytest.approx(r["b"]["left_s"])
    with DirectoryLock(tmp_path / "b", what="run directory"):  # a live writer of this host
        assert rows(st.status(tmp_path))["b"]["state"] == "running"
    assert rows(st.status(tmp_path))["b"]["state"] == "stopped"  # released: stopped again
    # a single run directory is its own status
    assert [x["path"] for x in st.status(tmp_path / "b")["runs"]] == ["."]


def test_a_half_written_row_is_skipped(tmp_path):
    stopped(tmp_path / "b", after=3)
    with open(tmp_path / "b" / "metrics.csv", "a", encoding="utf-8") as f:
        f.write("4,40,1.5")  # another process is writing this row
    assert rows(st.status(tmp_path))["b"]["done"] == 3


def test_new_runs_take_the_pace_of_finished_ones_of_their_kind(tmp_path, monkeypatch):
    run_experiment(config(1), tmp_path / "a", progress="quiet")
    other = load_config("gaot-demo", ["generations=9", "evaluation.episodes=1"], seed=5)
    planned = [(config(3), tmp_path / "c"), (other, tmp_path / "d")]
    monkeypatch.setattr(st, "_planned", lambda root, args: planned)
    s = st.status(tmp_path)
    r = rows(s)
    assert r["c"]["state"] == "new" and r["c"]["done"] == 0 and r["c"]["total"] == 6
    assert r["d"]["total"] == 9 and r["d"]["kind"] != r["a"]["kind"]
    assert s["left_s"] == pytest.approx(r["a"]["wall_s"])  # c at a's wall time; d unknown
    assert s["left_unknown"] == 1
    text = st.format_status(s)
    assert "1 finished, 0 running, 0 stopped, 2 not started (3 runs)" in text
    assert "new      c: 6 generations" in text and ", and 1 runs of no known pace yet" in text
    assert "  finished" not in text
    assert "  finished a: 6/6 generations (100.0 %)" in st.format_status(s, all_runs=True)


def test_a_kind_is_the_config_but_its_seed(tmp_path, monkeypatch):
    # the same algorithm, length and brain in another world setting: not the finished
    # run's pace (the fixed world's runs take minutes where the changing one's take half
    # an hour)
    run_experiment(config(1), tmp_path / "a", progress="quiet")
    other = load_config("gaot-demo", ["generations=6", "evaluation.episodes=2"], seed=1)
    planned = [(config(7), tmp_path / "c"), (other, tmp_path / "d")]
    monkeypatch.setattr(st, "_planned", lambda root, args: planned)
    r = rows(st.status(tmp_path))
    assert r["c"]["kind"] == r["a"]["kind"] and r["d"]["kind"] != r["a"]["kind"]
    assert r["d"]["kind"].split()[:2] == r["a"]["kind"].split()[:2] == ["gaot", "6"]
    assert st.status(tmp_path)["left_unknown"] == 1


def test_a_kind_without_finished_runs_takes_its_running_ones_projection(tmp_path, monkeypatch):
    stopped(tmp_path / "b")
    monkeypatch.setattr(st, "_planned", lambda root, args: [(config(3), tmp_path / "c")])
    s = st.status(tmp_path)
    b = rows(s)["b"]
    assert s["left_unknown"] == 0
    assert s["left_s"] == pytest.approx(b["left_s"] + b["wall_s"] + b["left_s"])


def test_a_reproduction_lists_the_runs_it_has_not_started(tmp_path):
    # a strong Capi & Doya reproduction of one arm, two seeds, nothing run yet
    args = {"format": "evobrains-reproduction", "version": 1, "paper": "capi-doya-2005",
            "seeds": 2, "seed_base": 3, "quick": False, "variant": "strong-portfolio-long",
            "arms": ["changing-ffnn"], "compare": None, "backend": "local", "address": "",
            "workers": 2}  # fmt: skip
    (tmp_path / "arguments.json").write_text(json.dumps(args))
    s = st.status(tmp_path)
    members = ("strong-pool", "strong-sparse-long")
    assert sorted(rows(s)) == [f"searches/{m}/changing-ffnn-seed{k}" for m in members
                               for k in (3, 4)]  # fmt: skip
    assert {r["total"] for r in s["runs"]} == {2500, 4000}
    assert s["counts"]["new"] == 4 and "not known yet (no pace for 4 runs)" in st.format_status(s)


def test_a_portfolio_copy_is_counted_where_it_ran(tmp_path):
    run_experiment(config(1), tmp_path / "searches" / "m" / "r", progress="quiet")
    import shutil

    shutil.copytree(tmp_path / "searches" / "m" / "r", tmp_path / "runs" / "r")
    best = json.loads((tmp_path / "runs" / "r" / "best.json").read_text())
    (tmp_path / "runs" / "r" / "best.json").write_text(json.dumps({**best, "portfolio": {}}))
    assert list(rows(st.status(tmp_path))) == ["searches/m/r"]


def test_no_run_is_one_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="holds no run"):
        st.status(tmp_path)
    with pytest.raises(ConfigError, match="allowed: a run directory or a reproduction"):
        st.status(tmp_path / "missing")
    r = subprocess.run([sys.executable, "-m", "evobrains.cli", "status", str(tmp_path)],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and "holds no run" in r.stderr


def test_cli_prints_the_status_and_its_json(tmp_path):
    stopped(tmp_path / "b")
    cmd = [sys.executable, "-m", "evobrains.cli", "status", str(tmp_path)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0 and "stopped  b: 2/6 generations (33.3 %)" in r.stdout
    j = json.loads(subprocess.run(cmd + ["--json"], capture_output=True, text=True).stdout)
    assert j["counts"]["stopped"] == 1 and j["runs"][0]["done"] == 2


def test_a_run_in_its_first_tenth_takes_the_pace_of_finished_ones(tmp_path):
    long = ["generations=30", "evaluation.episodes=1"]
    run_experiment(load_config("gaot-demo", long, seed=1), tmp_path / "a", progress="quiet")
    with pytest.raises(RunStopped):
        run_experiment(load_config("gaot-demo", long, seed=2), tmp_path / "b",
                       progress="quiet", stop_after=2)  # fmt: skip
    s = st.status(tmp_path)
    a, b = rows(s)["a"], rows(s)["b"]
    assert b["done"] == 2 and b["left_s"] == pytest.approx(b["wall_s"] / 2 * 28)  # its own
    assert s["left_s"] == pytest.approx(max(a["wall_s"] - b["wall_s"], 0.0))  # a's, less b's


def test_a_row_cut_inside_its_last_field_is_skipped(tmp_path):
    stopped(tmp_path / "b", after=3)
    text = (tmp_path / "b" / "metrics.csv").read_text()
    last = text.splitlines()[-1]
    # a fourth row as wide as the others but cut in its wall time, with no newline yet
    with open(tmp_path / "b" / "metrics.csv", "a", encoding="utf-8") as f:
        f.write("4" + last[1:-3])
    b = rows(st.status(tmp_path))["b"]
    assert b["done"] == 3 and b["wall_s"] == float(last.rsplit(",", 1)[1])


def test_an_arm_run_counts_its_examples(tmp_path):
    from evobrains.runs import run_active

    small = ["active.budget=36", "active.max_epochs=40", "active.candidates=12"]
    config = load_config("zhang-arm-passive", small, seed=2)
    run_active(config, tmp_path / "a", progress="quiet")
    with pytest.raises(RunStopped):
        run_active(load_config("zhang-arm-passive", small, seed=3), tmp_path / "b",
                   progress="quiet", stop_after=3)  # fmt: skip
    s = st.status(tmp_path)
    a, b = rows(s)["a"], rows(s)["b"]
    assert a["state"] == "finished" and a["unit"] == "examples" and a["done"] == a["total"] == 36
    assert b["state"] == "stopped" and 0 < b["done"] < 36 and b["kind"] == a["kind"]
    # its later rounds cost more: never less than the finished run's time less its own
    assert s["left_s"] >= a["wall_s"] - b["wall_s"] - 1e-9


def test_a_reproduction_without_a_plan_shows_what_it_holds(tmp_path):
    run_experiment(config(1), tmp_path / "runs" / "a", progress="quiet")
    args = {"format": "evobrains-reproduction", "version": 1, "paper": "zhang-arm",
            "seeds": 3, "seed_base": 0, "quick": True, "variant": "fair", "arms": None,
            "compare": None, "backend": "local", "address": "", "workers": 0}  # fmt: skip
    (tmp_path / "arguments.json").write_text(json.dumps(args))
    assert list(rows(st.status(tmp_path))) == ["runs/a"]  # zhang-arm lists no plan
    (tmp_path / "arguments.json").write_text(json.dumps({**args, "paper": "unknown-2099"}))
    assert list(rows(st.status(tmp_path))) == ["runs/a"]  # nor does a paper not here


def test_the_wall_time_is_no_less_than_the_longest_run_left():
    s = {"dir": "d", "counts": {"finished": 0, "running": 1, "stopped": 0, "new": 0},
         "runs": [], "left_s": 1200.0, "longest_left_s": 1200.0, "left_unknown": 0,
         "workers": 16}  # fmt: skip
    assert st.format_status(s).endswith(
        "run time left: about 20 min (core time: one run per core) (about 20 min on 16 workers)"
    )
    s = {**s, "left_unknown": 3}  # the runs left out come after the estimate they are not in
    tail = "(about 20 min on 16 workers), and 3 runs of no known pace yet"
    assert st.format_status(s).endswith(tail)


def test_a_reproduction_before_it_starts_is_priced_by_another_of_its_kind(tmp_path, monkeypatch):
    # the runs to come have no pace of their own; finished runs of the same kind elsewhere
    # (an archive) price them, and runs of another kind stay unknown
    run_experiment(config(1), tmp_path / "archive" / "a", progress="quiet")
    run_experiment(config(2), tmp_path / "archive" / "b", progress="quiet")
    other = load_config("gaot-demo", ["generations=9", "evaluation.episodes=1"], seed=5)
    here = tmp_path / "here"
    here.mkdir()
    planned = [(config(3), here / "c"), (config(4), here / "d"), (other, here / "e")]
    monkeypatch.setattr(st, "_planned", lambda root, args: planned)
    alone = st.status(here)
    assert alone["left_s"] == 0 and alone["left_unknown"] == 3
    s = st.status(here, pace_from=(tmp_path / "archive",))
    walls = [st.run_progress(tmp_path / "archive", tmp_path / "archive" / k).wall_s for k in "ab"]
    assert s["left_s"] == pytest.approx(2 * sum(walls) / 2) and s["left_unknown"] == 1
    assert s["borrowed_kinds"] == 1
    assert "1 kinds of run priced at the pace of the same kind in" in st.format_status(s)
    with pytest.raises(ConfigError, match="--pace-from: got"):
        st.status(here, pace_from=(tmp_path / "none",))
