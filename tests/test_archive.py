"""`evobrains archive`: finished runs without their checkpoints, merged across places, read
back by the report and continued by resume."""

import json
import shutil
import subprocess
import sys

import pytest

from evobrains.experiments.archive import ARCHIVED_FILES, archive
from evobrains.experiments.reproduce import build_report, reproduce, resume
from evobrains.params import ConfigError

DERIVED = ("claims.json", "remeasured.json", "levels.json")


def _quick(out, arms, seeds=2):
    reproduce("capi-doya-2005", out, seeds=seeds, quick=True, arms=list(arms), progress=False)
    return out


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A quick reproduction of one arm, two seeds, finished."""
    return _quick(tmp_path_factory.mktemp("arc") / "made", ["fixed-ffnn"])


def _files(root):
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*")
                  if p.is_file() and p.name != ".lock")  # fmt: skip


def test_an_archive_holds_the_numbers_without_checkpoints_and_reports_the_same(made, tmp_path):
    dest = tmp_path / "arc"
    done = archive(made, dest)
    assert sorted(done.copied) == ["runs/fixed-ffnn-seed0", "runs/fixed-ffnn-seed1"]
    assert done.kept == [] and done.left_out == []
    want = ["arguments.json", "reproduce.json"]
    for run in done.copied:
        want += [f"{run}/{f}" for f in ARCHIVED_FILES if (made / run / f).is_file()]
        assert (made / run / "checkpoint" / "state.npz").is_file()  # what is left behind
    assert _files(dest) == sorted(want)
    for f in _files(dest):
        if f.startswith("runs/"):
            assert (dest / f).read_bytes() == (made / f).read_bytes(), f
    build_report(dest)
    for f in DERIVED:  # the report from the archive is the reproduction's own
        assert (dest / f).read_bytes() == (made / f).read_bytes(), f
    assert (dest / "report.html").is_file() and "So far" not in (dest / "report.html").read_text()
    again = archive(made, dest)  # archiving again keeps what is there
    assert again.copied == [] and sorted(again.kept) == sorted(done.copied)


def test_a_copy_of_an_archive_resumes_only_the_missing_runs(made, tmp_path):
    archive(made, tmp_path / "arc")
    work = tmp_path / "work"
    shutil.copytree(tmp_path / "arc", work)
    shutil.rmtree(work / "runs" / "fixed-ffnn-seed1")
    resume(work, progress=False)
    assert not (work / "runs" / "fixed-ffnn-seed0" / "checkpoint").exists()  # kept, not rerun
    assert (work / "runs" / "fixed-ffnn-seed1" / "checkpoint").is_dir()  # run again
    for f in ("runs/fixed-ffnn-seed1/best.json", *DERIVED):
        assert (work / f).read_bytes() == (made / f).read_bytes(), f


def test_archives_of_two_arm_subsets_merge_into_one_reproduction(made, tmp_path):
    dest = tmp_path / "arc"
    archive(made, dest)
    other = _quick(tmp_path / "other", ["changing-ffnn"])
    done = archive(other, dest)
    assert sorted(done.copied) == ["runs/changing-ffnn-seed0", "runs/changing-ffnn-seed1"]
    args = json.loads((dest / "arguments.json").read_text())
    assert args["arms"] == ["fixed-ffnn", "changing-ffnn"]
    assert json.loads((dest / "reproduce.json").read_text())["arms"] == args["arms"]
    build_report(dest)
    rows = json.loads((dest / "remeasured.json").read_text())
    assert sorted({r["arm"] for r in rows}) == ["changing-ffnn", "fixed-ffnn"]
    mine = json.loads((other / "remeasured.json").read_text())
    assert [r for r in rows if r["arm"] == "changing-ffnn"] == mine  # each run as measured


def test_an_unfinished_run_is_left_out_and_named(made, tmp_path):
    src = tmp_path / "src"
    shutil.copytree(made, src)
    info_path = src / "runs" / "fixed-ffnn-seed1" / "run.json"
    info_path.write_text(json.dumps({**json.loads(info_path.read_text()), "status": "stopped"}))
    done = archive(src, tmp_path / "arc")
    assert done.copied == ["runs/fixed-ffnn-seed0"]
    assert done.left_out == ["runs/fixed-ffnn-seed1"]
    assert "left out 1 unfinished: runs/fixed-ffnn-seed1" in done.summary(tmp_path / "arc")
    assert not (tmp_path / "arc" / "runs" / "fixed-ffnn-seed1").exists()
    build_report(tmp_path / "arc")  # the report says what it is missing
    page = (tmp_path / "arc" / "report.html").read_text()
    assert "So far 1 of its 2 runs have finished and are reported here" in page


def test_another_result_of_a_run_is_refused_before_anything_is_written(made, tmp_path):
    dest = tmp_path / "arc"
    archive(made, dest)
    best = dest / "runs" / "fixed-ffnn-seed0" / "best.json"
    best.write_text(json.dumps({**json.loads(best.read_text()), "fitness": 99.0}))
    before = {f: (dest / f).read_bytes() for f in _files(dest)}
    with pytest.raises(ConfigError, match=r"holds another result of the run "
                                          r"'runs/fixed-ffnn-seed0'.*remove it"):  # fmt: skip
        archive(made, dest)
    assert {f: (dest / f).read_bytes() for f in _files(dest)} == before


def test_what_cannot_be_archived_is_one_clear_error(made, tmp_path):
    with pytest.raises(ConfigError, match=r"SRC: got .*; allowed: a run directory"):
        archive(tmp_path / "nothing", tmp_path / "arc")
    with pytest.raises(ConfigError, match=r"DEST: got .*which is SRC"):
        archive(made, made)
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match=r"DEST: got .*; allowed: a new or empty folder"):
        archive(made, tmp_path / "full")
    other = tmp_path / "arc"
    archive(made, other)
    args = json.loads((other / "arguments.json").read_text())
    (other / "arguments.json").write_text(json.dumps({**args, "seeds": 3}))
    want = r"an archive of another reproduction.*seeds 3.*allowed: the same reproduction .*seeds 2"
    with pytest.raises(ConfigError, match=want):
        archive(made, other)
    other_config = tmp_path / "oc"
    archive(made, other_config)
    toml = other_config / "runs" / "fixed-ffnn-seed0" / "config.toml"
    toml.write_text(toml.read_text().replace("seed = 0", "seed = 7"))
    with pytest.raises(ConfigError, match="holds a run of another config than"):
        archive(made, other_config)
    cli = subprocess.run([sys.executable, "-m", "evobrains.cli", "archive",
                          str(tmp_path / "nothing"), str(tmp_path / "x")],
                         capture_output=True, text=True)  # fmt: skip
    assert cli.returncode == 2 and cli.stderr.count("\n") == 1 and "SRC: got" in cli.stderr


def test_one_run_directory_archives_as_itself(made, tmp_path):
    run = made / "runs" / "fixed-ffnn-seed0"
    done = archive(run, tmp_path / "one")
    assert done.copied == ["fixed-ffnn-seed0"]
    assert _files(tmp_path / "one") == sorted(f for f in ARCHIVED_FILES if (run / f).is_file())
    cli = subprocess.run([sys.executable, "-m", "evobrains.cli", "archive", str(run),
                          str(tmp_path / "one")], capture_output=True, text=True)  # fmt: skip
    assert cli.returncode == 0
    dest = tmp_path / "one"
    assert cli.stdout.strip() == f"archived 1 finished runs in {dest} (0 new, 1 already there)"


def test_unfinished_runs_travel_with_their_checkpoints_and_resume(made, tmp_path):
    from evobrains.runs import RunDir, RunStopped, load_run_config, run_experiment

    src = tmp_path / "src"
    shutil.copytree(made, src)
    part = src / "runs" / "fixed-ffnn-seed1"
    config = load_run_config(RunDir(part))
    shutil.rmtree(part)
    with pytest.raises(RunStopped):
        run_experiment(config, part, progress="quiet", stop_after=5)
    assert archive(src, tmp_path / "plain").left_out == ["runs/fixed-ffnn-seed1"]
    dest = tmp_path / "arc"
    done = archive(src, dest, unfinished=True)
    assert done.copied == ["runs/fixed-ffnn-seed0"] and done.carried == ["runs/fixed-ffnn-seed1"]
    assert "1 unfinished, with their checkpoints: runs/fixed-ffnn-seed1" in done.summary(dest)
    assert (dest / "runs" / "fixed-ffnn-seed1" / "checkpoint" / "state.npz").is_file()
    assert not (dest / "runs" / "fixed-ffnn-seed0" / "checkpoint").exists()
    again = archive(src, dest, unfinished=True)  # as far as the one there: kept
    assert again.kept == ["runs/fixed-ffnn-seed0", "runs/fixed-ffnn-seed1"]
    work = tmp_path / "work"
    shutil.copytree(dest, work)
    resume(work, progress=False)  # the unfinished run goes on from generation 5
    for f in ("runs/fixed-ffnn-seed1/best.json", *DERIVED):
        assert (work / f).read_bytes() == (made / f).read_bytes(), f
    cut = (work / "runs" / "fixed-ffnn-seed1" / "metrics.csv").read_text().splitlines()
    whole = (made / "runs" / "fixed-ffnn-seed1" / "metrics.csv").read_text().splitlines()
    assert [r.rsplit(",", 1)[0] for r in cut] == [r.rsplit(",", 1)[0] for r in whole]
    final = archive(work, dest)  # the finished run replaces the unfinished one
    assert final.copied == ["runs/fixed-ffnn-seed1"]
    assert not (dest / "runs" / "fixed-ffnn-seed1" / "checkpoint").exists()
    test_files = _files(dest / "runs" / "fixed-ffnn-seed1")
    assert test_files == sorted(
        f for f in ARCHIVED_FILES if (made / "runs" / "fixed-ffnn-seed1" / f).is_file()
    )


def test_the_tuned_certificates_travel_and_pool_by_arm_and_seed(made, tmp_path):
    # a derived file, but minutes of tuning: carried, SRC's rows first, DEST's kept where
    # they differ (which one a report wants depends on its settings, unknown here)
    src = tmp_path / "src"
    shutil.copytree(made, src)
    dest = tmp_path / "arc"
    archive(src, dest)
    assert not (dest / "tuned.json").exists()  # nothing to carry
    (dest / "tuned.json").write_text(json.dumps([
        {"arm": "fixed-ffnn", "seed": 0, "fitness": 1.0},
        {"arm": "fixed-ffnn", "seed": 5, "fitness": 5.0}]))  # fmt: skip
    (src / "tuned.json").write_text(json.dumps([{"arm": "fixed-ffnn", "seed": 0, "fitness": 2.0}]))
    archive(src, dest)
    rows = json.loads((dest / "tuned.json").read_text())
    assert [(r["seed"], r["fitness"]) for r in rows] == [(0, 2.0), (0, 1.0), (5, 5.0)]
    archive(src, dest)  # again: nothing doubles
    assert json.loads((dest / "tuned.json").read_text()) == rows
    (src / "tuned.json").write_text('[{"arm": "fixed-ffnn"}]')
    before = _files(dest)
    with pytest.raises(ConfigError, match="SRC: .*tuned.json.* an arm and a seed"):
        archive(src, dest)
    assert _files(dest) == before
