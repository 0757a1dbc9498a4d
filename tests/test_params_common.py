"""The common parameter test (scikit-learn's pattern): every Params class of the package,
every field, every constraint rejects bad values with the one-line error made from it.

A new params class is tested by being defined: the classes are found by importing every
module of ``evobrains`` and walking ``Params.__subclasses__()``.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import pkgutil

import pytest

import evobrains
from evobrains.params import (
    Boolean,
    ConfigError,
    Constraint,
    Interval,
    ListOf,
    Options,
    Params,
    Text,
    _fmt,
)


def _all_params_classes() -> list[type[Params]]:
    for mod in pkgutil.walk_packages(evobrains.__path__, "evobrains."):
        try:
            importlib.import_module(mod.name)
        except ImportError:  # an optional extra (gymnasium, pettingzoo) not installed
            continue
    out, todo = [], list(Params.__subclasses__())
    while todo:
        cls = todo.pop()
        todo += cls.__subclasses__()
        if cls.__module__.startswith("evobrains."):
            out.append(cls)
    return sorted(set(out), key=lambda c: f"{c.__module__}.{c.__qualname__}")


CLASSES = _all_params_classes()


def bad_values(c: Constraint) -> list[object]:
    """Values that ``c`` must reject."""
    if isinstance(c, Interval):
        out: list[object] = ["text", True]
        # just outside a closed end: one below an int's, the next float past a float's (a
        # bound of 1e300 is not left by adding 1)
        below = (lambda x: x - 1) if c.kind is int else (lambda x: math.nextafter(x, -math.inf))
        above = (lambda x: x + 1) if c.kind is int else (lambda x: math.nextafter(x, math.inf))
        if c.low is not None:
            out.append(c.low if c.closed in ("right", "neither") else below(c.low))
        if c.high is not None:
            out.append(c.high if c.closed in ("left", "neither") else above(c.high))
        out.append(0.5 if c.kind is int else math.nan)
        return out
    if isinstance(c, Options):
        return ["__not_an_option__", True]
    if isinstance(c, Boolean):
        return ["yes", 1]
    if isinstance(c, Text):
        return [3, True]
    if isinstance(c, ListOf):
        out = ["not a list"]
        if c.length is not None:
            out.append([])
        return out
    raise AssertionError(f"no bad values known for {c!r}: add them here")


CASES = [
    pytest.param(cls, f.name, f.metadata["constraint"], bad, id=f"{cls.__name__}.{f.name}={bad!r}")
    for cls in CLASSES
    for f in dataclasses.fields(cls)
    for bad in bad_values(f.metadata["constraint"])
]


def test_the_classes_are_found():
    names = {c.__name__ for c in CLASSES}
    assert {
        "RunSettings",
        "EvaluationParams",
        "GaotParams",
        "SteadyStateParams",
        "BrainParams",
        "MultinetParams",
        "MLPParams",
        "ForagingParams",
        "TransportParams",
        "ArmParams",
        "FunctionParams",
        "ActiveParams",
    } <= names


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_defaults_are_valid_and_every_field_is_declared(cls):
    default = cls()
    assert cls.from_dict(default.to_dict()) == default
    for f in dataclasses.fields(cls):
        assert isinstance(f.metadata.get("constraint"), Constraint), f.name
        assert f.metadata.get("help"), f"{cls.__name__}.{f.name} has no help line"


@pytest.mark.parametrize("cls, name, constraint, bad", CASES)
def test_each_constraint_rejects_a_bad_value_with_one_line(cls, name, constraint, bad):
    with pytest.raises(ConfigError) as e:
        cls.from_dict({name: bad}, prefix="t.")
    shown = tuple(bad) if isinstance(bad, list) else bad
    assert str(e.value) == f"t.{name}: got {_fmt(shown)}; allowed: {constraint.describe()}"
