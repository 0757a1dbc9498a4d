import subprocess
import sys

import pytest


def cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "evobrains.cli", *args], capture_output=True, text=True, cwd=cwd
    )


@pytest.mark.parametrize(
    "args, names",
    [
        (["--set", "population=-3"], "population"),
        (["--set", "populaton=10"], "populaton: unknown key (did you mean 'population'?)"),
        (["--set", "gaot.selection_q=2"], "gaot.selection_q"),
        (["--set", 'gaot.arith_xover="two"'], "gaot.arith_xover"),
        (["--set", 'function.name="rastrign"'], "function.name"),
        (["--set", "steady_state.replace_fraction=0.1"], "steady_state"),
        (["--set", "evaluation.episodes=0"], "evaluation.episodes"),
        (["--set", 'task="nope"'], "task"),
        (["--seed", "-1"], "seed"),
    ],
)
def test_bad_config_exits_2_with_one_line_and_no_run_dir(tmp_path, args, names):
    out = tmp_path / "out"
    r = cli("run", "gaot-demo", *args, "--out", str(out), "--quiet")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert names in lines[0]
    assert not out.exists()


def test_unknown_preset_and_file(tmp_path):
    r = cli("run", "gaot-dem", "--quiet")
    assert r.returncode == 2 and "did you mean 'gaot-demo'" in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("population = [\n")
    r = cli("run", str(bad), "--quiet")
    assert r.returncode == 2 and "not valid TOML" in r.stderr


def test_existing_out_is_refused(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "x").write_text("keep")
    r = cli("run", "gaot-demo", "--out", str(out), "--quiet")
    assert r.returncode == 2 and "--out" in r.stderr
    assert (out / "x").read_text() == "keep"


def test_presets_lists_descriptions():
    r = cli("presets")
    assert r.returncode == 0
    assert "gaot-demo" in r.stdout and "rastrigin-10" in r.stdout


def test_a_closed_pipe_ends_quietly():
    # `evobrains presets | head -1`: the reader leaves before the output is flushed
    p = subprocess.Popen([sys.executable, "-m", "evobrains.cli", "presets"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait() == 141, err
    assert "Traceback" not in err and "BrokenPipe" not in err


def test_a_broken_pipe_elsewhere_is_an_error(monkeypatch):
    from evobrains import cli as cli_module

    def worker_pipe_breaks(args):
        raise BrokenPipeError(32, "a worker's pipe")

    monkeypatch.setitem(cli_module.COMMANDS, "presets", worker_pipe_breaks)
    with pytest.raises(BrokenPipeError):  # stdout is still open: not the reader leaving
        cli_module.main(["presets"])


def test_user_toml_extends_a_preset(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('extends = "gaot-demo"\ngenerations = 5\n[gaot]\nselection_q = 0.1\n')
    out = tmp_path / "r"
    r = cli("run", str(f), "--out", str(out), "--quiet", "--no-report")
    assert r.returncode == 0, r.stderr
    text = (out / "config.toml").read_text()
    assert "generations = 5" in text and "selection_q = 0.1" in text
    assert len((out / "metrics.csv").read_text().splitlines()) == 6


def test_resume_of_a_non_run(tmp_path):
    r = cli("resume", str(tmp_path))
    assert r.returncode == 2 and "run directory" in r.stderr


@pytest.mark.slow
@pytest.mark.ci
def test_bench_json_is_one_object_with_kernel_and_baseline():
    import json

    r = cli("bench", "--json", "--quick")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)  # exactly one JSON object on stdout
    for brain in ("ffnn", "grnn", "lrnn"):
        assert data[brain]["agent_steps_per_s"] > 0
        assert data[brain]["baseline_agent_steps_per_s"] > 0
    assert data["multinet"]["robot_steps_per_s"] > 0
    assert data["multinet"]["baseline_robot_steps_per_s"] > 0
    for search in ("paper_ga", "strong_search"):
        r = data["search"][search]
        assert r["episodes"] > 0 and r["episodes_per_s"] > 0 and 0.0 <= r["overhead"] < 1.0
    assert data["machine"]["cpu"]["model"] and data["machine"]["cpu"]["logical_cpus"] >= 1
