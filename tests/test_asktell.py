"""The declared ask/tell interface of the evolutionary algorithms, and that declaring it
changed no result.

Every algorithm of the registry is an :class:`~evobrains.evolution.base.AskTell` with its
four methods; one that leaves one out cannot be made. A tiny run of each registered
algorithm through ``run_experiment`` gives the metrics (without ``wall_s``) and best.json
recorded in ``tests/data/asktell_before.json`` before the interface was declared:
``python tests/test_asktell.py --record`` writes that file again (for a new algorithm).
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from evobrains.config import load_config
from evobrains.evolution import ALGORITHMS
from evobrains.evolution.base import AskTell, EvalRequest, GenerationStats, QualityDiversity
from evobrains.runs import run_experiment

RECORD = Path(__file__).parent / "data" / "asktell_before.json"
METHODS = ("ask", "tell", "state", "from_state")
SEED = 3
POPULATION = 20
GENERATIONS = 4


def _quality_diversity(cls: type) -> bool:
    """Whether the algorithm's tell takes descriptors, so its run needs a task that gives
    them (the foraging world; the function task has none)."""
    return issubclass(cls, QualityDiversity)


def _case(name: str) -> tuple[str, list[str]]:
    """The preset and overrides of the algorithm's tiny run."""
    params = ALGORITHMS[name][0]
    sets = [
        f'algorithm="{name}"',
        f"population={POPULATION}",
        f"generations={GENERATIONS}",
        "checkpoint_every=2",
        "checkpoint_min_s=0",
    ]
    if "initial" in {f.name for f in dataclasses.fields(params)}:
        sets.append(f"{name}.initial={POPULATION}")
    if _quality_diversity(ALGORITHMS[name][1]):
        return "foraging-lrnn-changing", [*sets, "evaluation.episodes=1"]
    return "rastrigin-10", sets


def _tiny_run(name: str, out: Path) -> dict[str, Any]:
    """metrics.csv without its wall_s column, and best.json, of the algorithm's tiny run."""
    preset, sets = _case(name)
    run_experiment(load_config(preset, sets, seed=SEED), out, progress="quiet")
    lines = (out / "metrics.csv").read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    keep = [i for i, h in enumerate(header) if h != "wall_s"]
    rows = [[line.split(",")[i] for i in keep] for line in lines]
    best = json.loads((out / "best.json").read_text(encoding="utf-8"))
    return {"preset": preset, "overrides": sets, "metrics": rows, "best": best}


# -- the declared interface -------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(ALGORITHMS))
def test_every_registered_algorithm_is_an_asktell_with_its_four_methods(name):
    cls = ALGORITHMS[name][1]
    assert issubclass(cls, AskTell), f"{name}: {cls.__name__} does not derive from AskTell"
    assert not inspect.isabstract(cls), f"{name}: abstract {sorted(cls.__abstractmethods__)}"
    for method in METHODS:
        owner = next(k for k in cls.__mro__ if method in vars(k))
        assert owner is not AskTell and owner is not QualityDiversity, f"{name}: no {method}"
        assert not getattr(vars(owner)[method], "__isabstractmethod__", False), method
    assert isinstance(inspect.getattr_static(cls, "from_state"), classmethod)
    assert cls.name == name


@pytest.mark.parametrize("name", sorted(ALGORITHMS))
def test_a_tell_of_descriptors_is_declared_by_the_type(name):
    cls = ALGORITHMS[name][1]
    params = inspect.signature(cls.tell).parameters
    assert ("descriptors" in params) == issubclass(cls, QualityDiversity)
    assert not hasattr(cls, "wants_descriptors")  # the type is the declaration, no flag


class _Untold(AskTell):
    """An algorithm that forgot its tell."""

    name = "untold"
    first_generation = 0

    def ask(self) -> EvalRequest:
        return EvalRequest(np.zeros((1, 1)), np.arange(1), 0, 0)

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return {}, {}

    def best(self) -> tuple[np.ndarray, float]:
        return np.zeros(1), 0.0

    @classmethod
    def from_state(cls, layout, params, arrays, meta, *, population, generations):
        return cls()


class _Told(_Untold):
    def tell(self, fitness: np.ndarray) -> GenerationStats | None:
        return None


def test_an_algorithm_without_tell_cannot_be_made():
    with pytest.raises(TypeError, match=r"abstract methods? '?tell\b"):
        _Untold()
    assert isinstance(_Told(), AskTell) and not isinstance(_Told(), QualityDiversity)


def test_a_quality_diversity_algorithm_needs_its_own_tell():
    """A tell without descriptors does not make an algorithm a quality-diversity one."""

    class Untold(QualityDiversity, _Told):
        def candidates(self, k: int) -> np.ndarray:
            return np.zeros((0, 1))

    with pytest.raises(TypeError, match=r"abstract methods? '?tell\b"):
        Untold()

    class Told(Untold):
        def tell(self, fitness, descriptors=None):
            return None

    assert isinstance(Told(), QualityDiversity)


# -- the results are the recorded ones --------------------------------------------------------


@pytest.mark.parametrize("name", sorted(ALGORITHMS))
def test_a_tiny_run_gives_the_recorded_result(name, tmp_path):
    recorded = json.loads(RECORD.read_text(encoding="utf-8"))
    assert name in recorded, (
        f"no recorded run of {name!r}: `python tests/test_asktell.py --record` records one"
    )
    got = _tiny_run(name, tmp_path / name)
    want = recorded[name]
    assert (got["preset"], got["overrides"]) == (want["preset"], want["overrides"])
    assert got["metrics"] == want["metrics"]
    assert got["best"] == want["best"]


def _record() -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        out = {name: _tiny_run(name, Path(tmp) / name) for name in sorted(ALGORITHMS)}
    RECORD.parent.mkdir(parents=True, exist_ok=True)
    RECORD.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"recorded {len(out)} algorithms into {RECORD.name}")


if __name__ == "__main__" and "--record" in sys.argv:
    _record()
