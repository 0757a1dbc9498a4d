"""One world convention: a spec sheet in the problem class's docstring under fixed headings,
and, for a compiled world, a constants NamedTuple whose every field states its units."""

from __future__ import annotations

import inspect

import pytest

from evobrains.worlds.arm import Arm
from evobrains.worlds.foraging import ForagingProblem
from evobrains.worlds.foraging.brain_rollout import WorldConsts
from evobrains.worlds.transport import TransportProblem
from evobrains.worlds.transport.physics import TransportConsts

HEADINGS = ("## Description", "## Observations", "## Actions", "## Arguments")


@pytest.mark.parametrize("cls", [ForagingProblem, TransportProblem, Arm], ids=lambda c: c.__name__)
def test_spec_sheet_in_the_class_docstring(cls):
    doc = inspect.getdoc(cls)
    positions = [doc.find(h) for h in HEADINGS]
    assert -1 not in positions and positions == sorted(positions), positions


@pytest.mark.parametrize("consts", [WorldConsts, TransportConsts], ids=lambda c: c.__name__)
def test_constants_are_a_namedtuple_with_a_comment_on_every_field(consts):
    assert issubclass(consts, tuple) and hasattr(consts, "_fields")
    lines = inspect.getsource(consts).splitlines()
    for name in consts._fields:
        line = next(ln for ln in lines if ln.strip().startswith(f"{name}:"))
        assert "#" in line, f"{consts.__name__}.{name}: say its units in a comment"
