"""Bad input never crashes: every key of every table of every preset, set to extreme and
ill-typed values, gives a run (exit 0) or one ConfigError line (exit 2), never a traceback,
and a refused config leaves nothing behind.

The CLI's ``evobrains run PRESET --set KEY=VALUE`` is ``load_config`` with that override,
then ``run_experiment`` (``run_active`` for an arm run), which builds the problem and the
algorithm before it writes anything; ``cli.main`` maps ConfigError to exit 2 and any other
exception is a traceback. Running the whole CLI per example is too slow, so the property
runs that layer in-process with a small budget (a few rows, one episode, stopped after the
first generation that selects), and a few real CLI runs check what the CLI adds: one line on
stderr, exit 2, nothing under ``--out``.

The keys come from the presets and the Params declarations (a new key or preset is tested by
being added); the values are the kinds that once crashed (1e308, -1e308, inf, nan, 1e-308,
2**63, a string, a list, a boolean) and hypothesis' floats, integers and text.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from unittest import mock

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from evobrains.config import ArmConfig, Config, load_config, preset_names
from evobrains.params import ConfigError, Params
from evobrains.runs import run_active, run_experiment
from evobrains.runs.runner import RunStopped

# an extreme value that is allowed may overflow inside numpy (a warning, not a crash)
pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

EXTREMES = ("1e308", "-1e308", "inf", "nan", "1e-308", str(2**63), "text", "[1, 2]", "true")


def tables(config: Config | ArmConfig) -> list[tuple[str, Params]]:
    """(prefix, params) of every table a config reads; the top-level keys have prefix ''."""
    if isinstance(config, ArmConfig):
        return [
            ("", config.run),
            ("arm.", config.arm),
            ("active.", config.active),
            ("mlp.", config.mlp),
        ]
    return [
        ("", config.run),
        (f"{config.run.algorithm}.", config.algorithm),
        ("evaluation.", config.evaluation),
        *((f"{name}.", section) for name, section in config.sections.items()),
    ]


def preset_keys(preset: str) -> list[str]:
    return [
        prefix + f.name
        for prefix, table in tables(load_config(preset))
        for f in dataclasses.fields(table)
    ]


PRESETS = preset_names()
CASES = [(preset, key) for preset in PRESETS for key in preset_keys(preset)]


def budget(preset: str) -> list[str]:
    """Overrides that make a preset's run small (each a valid value; the key under test comes
    after them, so it wins): a few rows, one episode, one thread, every checkpoint."""
    config = load_config(preset)
    if isinstance(config, ArmConfig):
        return ["active.max_epochs=5", "mlp.hidden=8"]
    out = ["population=8", "evaluation.episodes=1", "evaluation.threads=1", "checkpoint_min_s=0"]
    if hasattr(config.algorithm, "initial"):
        out.append(f"{config.run.algorithm}.initial=8")
    if config.evaluation.select_top:
        out += ["evaluation.select_top=2", "evaluation.select_episodes=1"]
    return out


def work(config: Config | ArmConfig) -> float:
    """About how many inner steps the small run takes: the run is skipped above a limit (a
    valid config whose value makes it long: a huge population or lifetime), its config still
    loaded and its problem still built."""
    if isinstance(config, ArmConfig):
        a, m = config.active, config.mlp
        rows = a.candidates * a.generations + config.arm.grid_n**3
        return float(rows * m.hidden * max(1, a.max_epochs)) / 10
    rows = config.run.population + getattr(config.algorithm, "initial", 0)
    rows *= config.evaluation.episodes
    s = config.sections
    if config.run.task == "foraging":
        w = s["world"]
        return rows * w.steps * w.substeps
    if config.run.task == "transport":
        w, b = s["world"], s["brain"]
        return rows * w.steps * w.n_robots * b.max_iterations * b.rings * b.per_ring / 20
    return rows * max(1, s["function"].dim)


WORK_LIMIT = 4e6


def outcome(preset: str, key: str, value: str, out: Path) -> str:
    """'ok', 'refused: <line>' or 'skipped' (valid, too long to run here); anything else the
    CLI would print as a traceback propagates."""
    try:
        config = load_config(preset, [*budget(preset), f"{key}={value}"])
        if work(config) > WORK_LIMIT:
            return "skipped"
        if isinstance(config, ArmConfig):
            run_active(config, out, progress="quiet", stop_after=1)
            return "ok"
        first = 0 if config.run.algorithm != "gaot" else 1  # GAOT's cycle selects after it
        run_experiment(config, out, progress="quiet", stop_after=first + 1)
    except RunStopped:
        return "ok"
    except ConfigError as e:
        line = str(e)
        assert line and "\n" not in line, (key, value, line)
        assert not out.exists(), f"{key}={value}: refused ({line}) but {out} was written"
        return f"refused: {line}"
    return "ok"


def check(preset: str, key: str, value: str) -> str:
    with tempfile.TemporaryDirectory() as tmp, mock.patch.object(os, "fsync", _no_fsync):
        return outcome(preset, key, value, Path(tmp) / "run")


def _no_fsync(fd: int) -> None:
    """The runs' writes go to a temporary folder: their durability is not tested here, and
    fsync would be most of an example's time."""


def holds(preset: str, key: str, value: str) -> None:
    """The property: a run, or one ConfigError line with nothing written."""
    check(preset, key, value)


def _representatives() -> list[tuple[str, str]]:
    """(preset, key) for every key once: the first preset that has it."""
    first: dict[str, str] = {}
    for preset, key in CASES:
        first.setdefault(key, preset)
    return [(preset, key) for key, preset in first.items()]


@pytest.mark.parametrize("value", EXTREMES)
def test_every_key_refuses_or_runs_an_extreme_value(value):
    for preset, key in _representatives():
        holds(preset, key, value)


@pytest.mark.slow
@pytest.mark.parametrize("preset", PRESETS)
def test_every_key_of_every_preset_refuses_or_runs_every_extreme_value(preset):
    for p, key in CASES:
        if p == preset:
            for value in EXTREMES:
                holds(preset, key, value)


def _toml_text(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


_SCALAR = st.one_of(
    st.sampled_from(EXTREMES),
    st.floats().map(repr),
    st.integers().map(str),
    st.text(st.characters(blacklist_characters="\x00"), max_size=12),
)
_ITEM = st.one_of(
    st.sampled_from(EXTREMES[:6]),
    st.floats().map(repr),
    st.integers().map(str),
    st.text(st.characters(codec="ascii", blacklist_categories=("Cc",)), max_size=6).map(_toml_text),
)
VALUES = st.one_of(_SCALAR, st.lists(_ITEM, max_size=4).map(lambda xs: f"[{', '.join(xs)}]"))
_SETTINGS = dict(
    deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow]
)


@given(case=st.sampled_from(CASES), value=VALUES)
@settings(max_examples=400, **_SETTINGS)
def test_any_value_of_any_key_is_refused_in_one_line_or_runs(case, value):
    holds(*case, value)


@pytest.mark.slow
@given(case=st.sampled_from(CASES), value=VALUES)
@settings(max_examples=4000, **_SETTINGS)
def test_any_value_of_any_key_is_refused_in_one_line_or_runs_at_length(case, value):
    holds(*case, value)


def test_every_preset_runs_on_the_small_budget():
    """The property is not empty: each preset's small run runs (the work limit skips none)."""
    for preset in PRESETS:
        assert check(preset, "seed", "1") == "ok", preset


@pytest.mark.parametrize(
    "override, names",
    [
        ("world.lifetime=1e308", "world.lifetime"),
        ("world.control_period=1e308", "world.control_period"),
        ("world.physics_dt=1e-308", "world.physics_dt"),
        ("gaot.selection_q=1e-308", "gaot.selection_q"),
    ],
)
def test_the_cli_refuses_what_once_crashed_in_one_line(tmp_path, override, names):
    out = tmp_path / "out"
    r = subprocess.run(
        [sys.executable, "-m", "evobrains.cli", "run", "foraging-lrnn-changing"]
        + ["--set", override, "--out", str(out), "--quiet", "--no-report"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert lines[0].startswith("evobrains: error: ") and names in lines[0]
    assert not out.exists()
