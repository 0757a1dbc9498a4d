"""Capi & Doya's variants as files: every variant's runs are the configs recorded in
tests/data/variant_configs.json (each job's config against its preset's, for every arm, quick
or not), a user's file is checked with one clear error, and a reproduction records and resumes
any of them."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from evobrains.config import load_config
from evobrains.experiments import reproduce as registry
from evobrains.experiments.capi_doya_2005 import driver
from evobrains.experiments.capi_doya_2005.variant_files import (
    FOLDER,
    parse_variant,
    study_names,
    study_variant,
)
from evobrains.params import ConfigError

RECORDED = json.loads((Path(__file__).parent / "data" / "variant_configs.json").read_text())
# the variants --variant offered before they became files, each recorded by its name
OLD_NAMES = (
    "paper",
    "robust",
    "solve",
    "strong-base",
    "strong-focus",
    "strong-stage",
    "strong-exchange",
    "strong-pool",
    "strong-sparse",
    "strong-sparse-long",
    "strong-portfolio",
    "strong-portfolio-long",
)


def _flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        out.update(_flat(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


def _changes(config, preset, seed):
    """A job's config against its preset's at the same seed: the keys it changes, the tables
    it drops (another algorithm's)."""
    got, base = _flat(config.to_dict()), _flat(load_config(preset, seed=seed).to_dict())
    changed = {k: v for k, v in sorted(got.items()) if k not in base or base[k] != v}
    return changed, sorted({k.split(".")[0] for k in base if k not in got})


@pytest.mark.parametrize("key", sorted(RECORDED))
def test_every_variant_makes_the_configs_recorded(key):
    name, budget = key.split("|")
    want = RECORDED[key]
    for base in (0, 7):  # a job is the same at every seed, but for the seed
        args = {"variant": name, "quick": budget == "quick", "seeds": 1, "seed_base": base}
        jobs = driver.planned_runs(Path("out"), args)
        assert [p.relative_to("out").as_posix() for _, p in jobs] == [
            w["run"].format(seed=base) for w in want
        ]
        for (config, _), w in zip(jobs, want):
            assert config.run.seed == base
            assert _changes(config, w["preset"], base) == (w["changes"], w["removed"]), w["run"]


def test_the_recorded_configs_can_fail():
    (config, _), *_ = driver.planned_runs(Path("out"), {"variant": "robust", "seeds": 1})
    w = RECORDED["robust|full"][0]
    assert _changes(config, w["preset"], 0) == (w["changes"], w["removed"])
    other = load_config(w["preset"], ["evaluation.episodes=4", "gaot.reevaluate=true"], seed=0)
    assert _changes(other, w["preset"], 0) != (w["changes"], w["removed"])


def test_every_old_name_is_a_file_and_strong_is_its_record():
    assert set(OLD_NAMES) == set(study_names())
    assert {k.split("|")[0] for k in RECORDED} == set(OLD_NAMES)
    assert driver.VARIANTS == {"paper": "paper", "strong": "strong-portfolio-long"}
    strong = driver.resolve_variant("strong")
    assert strong is driver.resolve_variant("strong-portfolio-long")
    assert strong.name == "strong-portfolio-long"  # what a reproduction records
    assert strong.members == ("strong-sparse-long", "strong-pool")
    for quick in (False, True):
        alias, name = (
            [
                (c.to_dict(), p)
                for c, p in driver.planned_runs(Path("o"), {"variant": v, "quick": quick})
            ]
            for v in ("strong", "strong-portfolio-long")
        )
        assert alias == name


def test_each_file_holds_a_one_line_note_and_what_it_changes():
    for name in study_names():
        v = study_variant(name)
        assert v.note and "\n" not in v.note, name
        assert parse_variant(v.record(), name, name) == v  # its record reads back the same
        text = (FOLDER / f"{name}.toml").read_text()
        assert "docs/forks.md" in text, name  # where its record is
        if v.members:  # a portfolio: its members' runs, none of its own
            assert not (v.overrides or v.brains or v.environments), name
            assert all(not study_variant(m).members for m in v.members), name


def test_the_listing_gives_each_variant_its_episodes_a_run(capsys):
    from evobrains.cli import main

    assert main(["variants", "capi-doya-2005"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(study_names())
    rows = {line.split()[0]: line for line in lines}
    assert "2,638" in rows["paper"] and "--variant paper" in rows["paper"]
    assert "about 1,503,600" in rows["strong-base"]  # (1000 + 1000 x 500) x 3 + 30 x 20
    assert "about 9,757,200" in rows["strong-portfolio-long"]  # its members' sum
    assert "--variant strong " in rows["strong-portfolio-long"]
    assert "--variant-file strong-pool" in rows["strong-pool"]
    assert "at least 151,800" in rows["robust"]  # every row, each generation, 3 episodes
    for name in study_names():
        assert study_variant(name).note in rows[name]
    # the notes' budgets agree with the configs' (an archive search's, in millions)
    for name in study_names():
        v = study_variant(name)
        if v.archive:
            said = float(v.note.split(" M episodes per run")[0].rsplit(" ", 1)[1])
            counted = int(driver.episodes_per_run(v).split()[-1].replace(",", ""))
            assert counted == pytest.approx(said * 1e6, rel=0.005), name


def test_the_archive_searches_are_the_ones_named_strong():
    # the report names the search by this prefix (figures.write_report)
    archive = {n for n in study_names() if study_variant(n).archive}
    assert archive == {n for n in study_names() if n.startswith("strong")}
    assert driver.archive_search({"variant": "strong-pool"})
    assert not driver.archive_search({"variant": "robust"})
    assert not driver.archive_search({})  # the paper's


def _write(tmp_path, text, name="mine.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize(
    "text, message",
    [
        (
            'note = "x"\noverride = []\n',
            r"key: got 'override'; allowed: .*did you mean 'overrides'",
        ),
        ("overrides = []\n", "note: got None; allowed: one line of text"),
        ('note = "x"\novertides = 3\n', "key: got 'overtides'"),
        (
            'note = "x"\noverrides = "generations=5"\n',
            "overrides: got 'generations=5'; allowed: a list",
        ),
        ('note = "x"\noverrides = ["generations"]\n', r"overrides\[0\]: got 'generations'"),
        (
            'note = "x"\noverrides = ["generation=5"]\n',
            r"overrides \(arm fixed-ffnn\): generation: ",
        ),
        ('note = "x"\n[brains]\nfnn = []\n', "brains: got 'fnn'; allowed: keys ffnn, grnn, lrnn"),
        (
            'note = "x"\n[environments]\nchanging = ["map_elites.bins=3"]\n',
            r"environments.changing \(",
        ),
        (
            'note = "x"\nmembers = ["strong-pool", "strong-portfolio"]\n',
            "members: got .* not portf",
        ),
        (
            'note = "x"\nmembers = ["strong-pool"]\noverrides = ["generations=5"]\n',
            "none in a port",
        ),
        ('note = "x"\nepisodes = 0\n', "episodes: got 0; allowed: an integer >= 1"),
        ('note = "x\n', "not TOML"),
    ],
)
def test_a_users_file_is_checked_with_one_clear_error(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError, match=message) as e:
        driver.read_variant_file(path)
    assert str(e.value).startswith(f"variant file {path}: ") and "\n" not in str(e.value)


def test_names_and_paths_resolve_or_say_what_is_allowed(tmp_path):
    assert driver.read_variant_file("strong-focus") == ("strong-focus", None)
    assert driver.read_variant_file("strong") == ("strong-portfolio-long", None)
    own = str(FOLDER / "strong-pool.toml")  # the study's own file, by its path
    assert driver.read_variant_file(own) == ("strong-pool", None)
    with pytest.raises(ConfigError, match=r"got 'strong-fcus' \(did you mean 'strong-focus'"):
        driver.read_variant_file("strong-fcus")
    with pytest.raises(ConfigError, match="allowed: a readable .toml file"):
        driver.read_variant_file(str(tmp_path / "none.toml"))
    clash = _write(tmp_path, 'note = "x"\n', "strong-pool.toml")
    with pytest.raises(ConfigError, match="one of the study's variants; allowed: a file of an"):
        driver.read_variant_file(clash)
    mod = registry.driver("capi-doya-2005")
    hint = r"--variant: got 'strong-focus'; allowed: paper, strong \(the variant strong-focus runs"
    with pytest.raises(ConfigError, match=hint + " by --variant-file strong-focus"):
        registry._what(mod, "capi-doya-2005", 1, 0, True, "strong-focus", None)
    with pytest.raises(ConfigError, match="allowed: one of the two"):
        registry._what(mod, "capi-doya-2005", 1, 0, True, "paper", None, None, "robust")
    arm = registry.driver("zhang-arm")
    with pytest.raises(ConfigError, match=r"allowed: none \(zhang-arm has no variant files\)"):
        registry._what(arm, "zhang-arm", 1, 0, True, None, None, None, "robust")


def test_the_cli_refuses_a_bad_file_with_status_2_and_no_traceback(tmp_path):
    path = _write(tmp_path, 'note = "x"\n[brains]\nfnn = []\n')
    command = ["reproduce", "capi-doya-2005", "--variant-file", path, "--out", str(tmp_path / "o")]
    r = subprocess.run(
        [sys.executable, "-m", "evobrains.cli", *command], capture_output=True, text=True
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == [
        f"evobrains: error: variant file {path}: brains: got 'fnn'; allowed: keys ffnn, grnn, "
        "lrnn (did you mean 'ffnn'?)"
    ]
    assert not (tmp_path / "o").exists()


def _no_runs(monkeypatch):
    ran = []
    monkeypatch.setattr(driver, "run_jobs", lambda jobs, **kw: ran.append(jobs))
    monkeypatch.setattr(driver, "build_report", lambda out, **kw: [])
    return ran


def test_a_users_file_is_recorded_so_that_its_reproduction_resumes_without_it(
    tmp_path, monkeypatch
):
    ran = _no_runs(monkeypatch)
    focus = study_variant("strong-focus")
    overrides = [*focus.overrides, "evaluation.episodes=6"]
    text = (
        'note = "strong-focus with twice the episodes"\n'
        f"overrides = {json.dumps(overrides)}\n"
        f"[brains]\nffnn = {json.dumps(list(focus.brains['ffnn']))}\n"
    )
    path = _write(tmp_path, text, "focus-6.toml")
    out = tmp_path / "o"
    given = {"seeds": 1, "quick": True, "arms": ["changing-ffnn"], "progress": False}
    registry.reproduce("capi-doya-2005", out, variant_file=path, **given)
    args = json.loads((out / "arguments.json").read_text())
    assert args["variant"] == "focus-6" and args["variant_file"]["overrides"] == overrides
    info = json.loads((out / "reproduce.json").read_text())
    assert info["variant"] == "focus-6" and info["variant_file"] == args["variant_file"]
    assert info["overrides"] == [*overrides, *driver.QUICK_OVERRIDES]
    assert driver.archive_search(info)
    ((config, run),) = ran[0]
    arm = next(a for a in driver.ARMS if a.id == "changing-ffnn")
    mine = [*driver.arm_overrides(arm, focus, quick=True), "evaluation.episodes=6"]
    assert config.to_dict() == load_config(arm.preset, mine, seed=0).to_dict()
    assert run == out / "runs" / "changing-ffnn-seed0"
    Path(path).unlink()  # the file is gone: the record runs the same jobs
    registry.resume(out, progress=False)
    assert [(c.to_dict(), p) for c, p in ran[1]] == [(c.to_dict(), p) for c, p in ran[0]]
    # the same name with other contents is another reproduction
    _write(tmp_path, text.replace("=6", "=5"), "focus-6.toml")
    with pytest.raises(ConfigError, match="which holds another reproduction"):
        registry.reproduce("capi-doya-2005", out, variant_file=path, **given)


def test_an_old_name_recorded_still_runs_and_continues(tmp_path, monkeypatch):
    """A reproduction that recorded any of the old variant names resumes with the same runs;
    asking for its files by name continues it too."""
    ran = _no_runs(monkeypatch)
    given = {"seeds": 1, "quick": True, "arms": ["2tactile-ffnn"], "progress": False}
    for name in OLD_NAMES:
        out = tmp_path / name
        registry.reproduce("capi-doya-2005", out, variant_file=name, **given)
        args = json.loads((out / "arguments.json").read_text())
        assert args["variant"] == name and args["variant_file"] is None
        registry.resume(out, progress=False)
        registry.reproduce("capi-doya-2005", out, variant_file=name, **given)
        runs = {json.dumps([(c.to_dict(), str(p)) for c, p in jobs]) for jobs in ran[-3:]}
        assert len(runs) == 1, name
