"""The examples that connect outside libraries run end to end with a tiny budget.

Each is skipped where its library is not installed (CI installs neither evosax nor
Stable-Baselines3): run them from an environment that has it.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(script: str, *args: str) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / script), *args],
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-4000:]
    return out.stdout


def test_evosax_example():
    pytest.importorskip("evosax")
    text = _run("evosax_foraging.py", "--budget", "36", "--popsize", "18", "--test-episodes", "2")
    assert "done: 36 evaluations in 2 generations" in text
    assert "generation    0" in text


@pytest.mark.parametrize("algo", ["ppo", "recurrent"])
def test_sb3_example(algo):
    pytest.importorskip("stable_baselines3")
    if algo == "recurrent":
        pytest.importorskip("sb3_contrib")
    small = ["--num-envs", "2", "--n-steps", "32", "--lifetime", "2.0", "--test-episodes", "2"]
    text = _run("sb3_ppo_foraging.py", "--algo", algo, "--budget", "128", *small)
    assert f"{algo}: 128 steps (3 episodes)" in text
    assert "test fitness over 2 episodes" in text
