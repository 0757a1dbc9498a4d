"""Continuing a run past its total (``resume_run(..., generations=N)``, ``evobrains resume DIR
--generations N``): for an algorithm that never reads its total the continued run is, bit for
bit, the run a config with that total makes; for one that does it is refused."""

import json
import tomllib
from pathlib import Path

import pytest

from evobrains.cli import main
from evobrains.config import load_config
from evobrains.params import ConfigError
from evobrains.runs import RunStopped, resume_run, run_experiment

# the small strong search of test_qd_runs, its generations overridden
from test_qd_runs import SMALL as STRONG
from test_qd_runs import _best, _rows


def _config(path):
    return tomllib.loads((Path(path) / "config.toml").read_text())


def _strong(generations, seed=3):
    return load_config("foraging-lrnn-changing-strong", [*STRONG, f"generations={generations}"],
                       seed=seed)  # fmt: skip


def test_a_finished_archive_search_continued_is_the_longer_run(tmp_path):
    longer = run_experiment(_strong(6), tmp_path / "six", progress="quiet")
    run_experiment(_strong(3), tmp_path / "three", progress="quiet")
    short_best = _best(tmp_path / "three")
    got = resume_run(tmp_path / "three", progress="quiet", generations=6)
    assert got.generations == 6 == longer.generations
    assert _rows(tmp_path / "three") == _rows(tmp_path / "six")
    assert _best(tmp_path / "three") == _best(tmp_path / "six") != short_best
    assert _config(tmp_path / "three") == _config(tmp_path / "six")
    # done now: a plain resume keeps it, a second extension to the same total changes nothing
    assert resume_run(tmp_path / "three", progress="quiet").generations == 6
    resume_run(tmp_path / "three", progress="quiet", generations=6)
    assert _rows(tmp_path / "three") == _rows(tmp_path / "six")


def test_an_extended_run_is_unfinished_until_it_ends(tmp_path):
    from evobrains.runs.extend import extended
    from evobrains.runs.rundir import RunDir
    from evobrains.runs.runner import load_run_config

    run_experiment(_strong(2), tmp_path / "r", progress="quiet")
    rd = RunDir(tmp_path / "r")
    assert rd.info()["status"] == "finished"
    extended(rd, load_run_config(rd), 4)  # as a kill right after it would leave the run
    assert rd.info()["status"] == "running" and _config(tmp_path / "r")["generations"] == 4
    resume_run(tmp_path / "r", progress="quiet")
    assert rd.info()["status"] == "finished" and _rows(tmp_path / "r")[-1].startswith("4,")


def test_a_stopped_run_continued_to_a_new_total(tmp_path):
    run_experiment(_strong(5, seed=1), tmp_path / "five", progress="quiet")
    with pytest.raises(RunStopped):
        run_experiment(_strong(3, seed=1), tmp_path / "part", progress="quiet", stop_after=1)
    resume_run(tmp_path / "part", progress="quiet", generations=5)
    assert _rows(tmp_path / "part") == _rows(tmp_path / "five")
    assert _best(tmp_path / "part") == _best(tmp_path / "five")


def _rastrigin(*extra):
    return load_config(
        "rastrigin-10",
        ["population=30", "checkpoint_every=3", "checkpoint_min_s=0", *extra],
        seed=2,
    )


def test_gaot_without_non_uniform_mutations_continues_exactly(tmp_path):
    plain = ["gaot.multi_nonunif_mutation=[0, 3.0]", "gaot.nonunif_mutation=[0, 3.0]"]
    run_experiment(_rastrigin(*plain, "generations=12"), tmp_path / "long", progress="quiet")
    run_experiment(_rastrigin(*plain, "generations=7"), tmp_path / "short", progress="quiet")
    resume_run(tmp_path / "short", progress="quiet", generations=12)
    assert _rows(tmp_path / "short") == _rows(tmp_path / "long")
    assert _best(tmp_path / "short") == _best(tmp_path / "long")


def test_algorithms_that_read_their_total_are_refused_before_any_change(tmp_path):
    run_experiment(_rastrigin("generations=5"), tmp_path / "ga", progress="quiet")
    before = (tmp_path / "ga" / "config.toml").read_text(), _rows(tmp_path / "ga")
    with pytest.raises(ConfigError, match=r"--generations: got 9; allowed: 5.*non-uniform"):
        resume_run(tmp_path / "ga", progress="quiet", generations=9)
    assert ((tmp_path / "ga" / "config.toml").read_text(), _rows(tmp_path / "ga")) == before
    with pytest.raises(ConfigError, match=r"got 4; allowed: an integer >= the run's 5"):
        resume_run(tmp_path / "ga", progress="quiet", generations=4)
    restarts = load_config("foraging-lrnn-changing-strong",
                           [*STRONG, "generations=4", "map_elites.restarts=2"], seed=3)  # fmt: skip
    run_experiment(restarts, tmp_path / "re", progress="quiet")
    with pytest.raises(ConfigError, match="restarts"):
        resume_run(tmp_path / "re", progress="quiet", generations=8)


def test_cli_continues_a_run_and_refuses_a_reproduction(tmp_path, capsys):
    run_experiment(_strong(2), tmp_path / "r", progress="quiet")
    assert main(["resume", str(tmp_path / "r"), "--generations", "3", "--quiet"]) == 0
    assert _config(tmp_path / "r")["generations"] == 3
    assert main(["resume", str(tmp_path / "r"), "--generations", "1"]) == 2
    assert "--generations: got 1" in capsys.readouterr().err
    (tmp_path / "repro").mkdir()
    (tmp_path / "repro" / "reproduce.json").write_text(json.dumps({"paper": "capi-doya-2005"}))
    assert main(["resume", str(tmp_path / "repro"), "--generations", "9"]) == 2
    assert "only with a search's run directory" in capsys.readouterr().err
