"""Declarative parameter checks: constraints are data, the error message is made from them.

Modelled on scikit-learn's ``_param_validation``. A params dataclass derives from
:class:`Params` and declares each field with :func:`param`::

    @dataclass(frozen=True)
    class ForagingParams(Params):
        arena_size: float = param(5.0, Interval(float, 0, None, closed="neither"),
                                  "side of the square arena, m")

Building it (``ForagingParams(arena_size=-1)``) or loading it from a TOML table
(``ForagingParams.from_dict({...}, prefix="world.")``) checks every field and raises one
:class:`ConfigError` whose message names the key, the value and what is allowed::

    world.arena_size: got -1; allowed: a number > 0

Unknown keys are an error with a close-match suggestion. A quantity computed from several
fields that must stay in bounds of its own (steps per episode = lifetime / control_period)
is declared in the class's ``derived`` tuple (:class:`Derived`), and its message is made the
same way, naming every field it reads::

    world.lifetime, world.control_period: got lifetime = 1e+308, control_period = 0.05, so
    steps per episode (lifetime / control_period) = inf; allowed: values whose steps per
    episode is an integer in [1, 10000000]

A derived quantity may read a key outside its table (the run's ``population``): it is then
checked by ``check_derived(population=...)``, which the config loader calls. Other
cross-field rules go in ``_check_fields``, which calls ``self._fail(field, value, allowed)``;
it runs before the derived checks, so it must not assume that they hold.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Self

__all__ = [
    "ConfigError",
    "Constraint",
    "Interval",
    "Options",
    "Boolean",
    "Text",
    "ListOf",
    "Derived",
    "whole",
    "Params",
    "param",
    "suggest",
]


class ConfigError(ValueError):
    """One clear line: the key, the value and what is allowed. The CLI prints it and exits 2."""


def _fmt(value: object) -> str:
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e16:
        return repr(value)
    return repr(value) if not isinstance(value, (list, tuple)) else str(list(value))


def _fmt_big(value: object) -> str:
    """``_fmt``, with a huge integer (a derived count) written as the nearest float."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**16:
        try:
            return repr(float(value))
        except OverflowError:
            return f"about {'-' if value < 0 else ''}1e+{len(str(abs(value))) - 1}"
    return _fmt(value)


class Constraint:
    """A check with a description that completes the sentence 'allowed: ...'."""

    def is_valid(self, value: object) -> bool:  # pragma: no cover - interface
        raise NotImplementedError

    def describe(self) -> str:  # pragma: no cover - interface
        raise NotImplementedError

    def coerce(self, value: object) -> object:
        """Normalise a valid value (int -> float for float fields, list -> tuple)."""
        return value


@dataclass(frozen=True)
class Interval(Constraint):
    """A real or integer number in an interval; ``None`` bounds are open-ended."""

    kind: type
    low: float | None = None
    high: float | None = None
    closed: str = "both"  # "both", "left", "right" or "neither"

    def is_valid(self, value: object) -> bool:
        if isinstance(value, bool):
            return False
        if self.kind is int:
            if not isinstance(value, int):
                return False
        elif not isinstance(value, (int, float)) or not math.isfinite(value):
            return False
        lo_ok = self.low is None or (
            value >= self.low if self.closed in ("both", "left") else value > self.low
        )
        hi_ok = self.high is None or (
            value <= self.high if self.closed in ("both", "right") else value < self.high
        )
        return lo_ok and hi_ok

    def coerce(self, value: object) -> object:
        return float(value) if self.kind is float else value

    def describe(self) -> str:
        what = "an integer" if self.kind is int else "a number"
        lo_b = "[" if self.closed in ("both", "left") else "("
        hi_b = "]" if self.closed in ("both", "right") else ")"
        if self.low is None and self.high is None:
            return what
        if self.high is None:
            return f"{what} {'>=' if lo_b == '[' else '>'} {_fmt(self.low)}"
        if self.low is None:
            return f"{what} {'<=' if hi_b == ']' else '<'} {_fmt(self.high)}"
        return f"{what} in {lo_b}{_fmt(self.low)}, {_fmt(self.high)}{hi_b}"


@dataclass(frozen=True)
class Options(Constraint):
    """One of a fixed set of values; ``aliases`` ((old, canonical), ...) are accepted too and
    stored as their canonical value (a renamed option keeps old configs working)."""

    values: tuple
    aliases: tuple[tuple[Any, Any], ...] = ()

    def is_valid(self, value: object) -> bool:
        return (
            isinstance(value, (str, int, float))
            and not isinstance(value, bool)
            and (value in self.values or value in dict(self.aliases))
        )

    def coerce(self, value: object) -> object:
        return dict(self.aliases).get(value, value)

    def describe(self) -> str:
        text = "one of " + ", ".join(_fmt(v) for v in self.values)
        if self.aliases:
            text += " (" + ", ".join(f"{_fmt(a)} = {_fmt(c)}" for a, c in self.aliases) + ")"
        return text


@dataclass(frozen=True)
class Boolean(Constraint):
    def is_valid(self, value: object) -> bool:
        return isinstance(value, bool)

    def describe(self) -> str:
        return "true or false"


@dataclass(frozen=True)
class Text(Constraint):
    def is_valid(self, value: object) -> bool:
        return isinstance(value, str)

    def describe(self) -> str:
        return "a string"


@dataclass(frozen=True)
class ListOf(Constraint):
    """A list whose items each satisfy ``item``; ``length`` fixes the length if given."""

    item: Constraint
    length: int | None = None
    min_length: int = 0

    def is_valid(self, value: object) -> bool:
        if not isinstance(value, (list, tuple)):
            return False
        if self.length is not None and len(value) != self.length:
            return False
        return len(value) >= self.min_length and all(self.item.is_valid(v) for v in value)

    def coerce(self, value: object) -> object:
        return tuple(self.item.coerce(v) for v in value)  # type: ignore[union-attr]

    def describe(self) -> str:
        n = f"{self.length} " if self.length is not None else ""
        if self.length is None and self.min_length > 0:
            n = f"at least {self.min_length} "
        return f"a list of {n}items, each {self.item.describe()}"


class _Undefined:
    """The value of a derived quantity whose computation fails (a division by zero)."""

    def __init__(self, why: str) -> None:
        self.why = why

    def __repr__(self) -> str:
        return f"undefined ({self.why})"


def whole(x: float) -> float | int:
    """``x`` rounded to the nearest integer when finite (as ``int(round(x))``), else ``x``
    itself (inf, nan): a derived count whose constraint then rejects it by name."""
    return int(round(x)) if math.isfinite(x) else x


@dataclass(frozen=True)
class Derived:
    """A quantity computed from fields (and keys outside the table, see ``uses``) that must
    satisfy a constraint of its own; declared in a Params class's ``derived`` tuple.

    ``what`` names it ("steps per episode"), ``formula`` shows how it is computed
    ("lifetime / control_period"), ``uses`` lists what it reads, in the order the message
    names them: the table's fields, or top-level keys given to ``check_derived``.
    ``compute`` gets those values in that order; an arithmetic error it raises (a
    division by zero, an overflow) makes the quantity undefined, which no constraint allows.
    """

    what: str
    formula: str
    uses: tuple[str, ...]
    compute: Callable[..., object]
    constraint: Constraint

    def value(self, values: Mapping[str, object]) -> object:
        try:
            return self.compute(*(values[name] for name in self.uses))
        except (ArithmeticError, ValueError) as e:  # ZeroDivisionError, OverflowError
            return _Undefined(str(e) or type(e).__name__)


def param(default: Any, constraint: Constraint, help: str = "") -> Any:
    """A dataclass field carrying its constraint and a one-line help (with units)."""
    if isinstance(default, (list, dict)):
        raise TypeError("use a tuple for list defaults")
    return dataclasses.field(default=default, metadata={"constraint": constraint, "help": help})


def suggest(word: str, allowed: Sequence[str]) -> str:
    """' (did you mean 'x'?)' for a close match, else ''."""
    close = difflib.get_close_matches(word, list(allowed), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


@dataclass(frozen=True)
class Params:
    """Base of every params dataclass: fields are checked on construction."""

    _prefix: ClassVar[str] = ""
    derived: ClassVar[tuple[Derived, ...]] = ()

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            constraint = f.metadata.get("constraint")
            if constraint is None:
                continue
            value = getattr(self, f.name)
            if not constraint.is_valid(value):
                self._fail(f.name, value, constraint.describe())
            object.__setattr__(self, f.name, constraint.coerce(value))
        self._check_fields()
        self._check_derived({}, outside=False)

    def check_derived(self, **outside: object) -> None:
        """Check the derived quantities that read keys outside the table, given here by
        their top-level names (``population=500``)."""
        self._check_derived(outside, outside=True)

    def _check_derived(self, given: Mapping[str, object], *, outside: bool) -> None:
        names = set(self.field_names())
        for d in self.derived:
            reads_outside = not all(u in names for u in d.uses)
            if reads_outside != outside:
                continue  # checked on construction, or by check_derived
            values = {u: getattr(self, u) if u in names else given[u] for u in d.uses}
            value = d.value(values)
            if not d.constraint.is_valid(value):
                prefix = getattr(self, "_error_prefix", "")
                keys = ", ".join(f"{prefix}{u}" if u in names else u for u in d.uses)
                got = ", ".join(f"{u} = {_fmt(values[u])}" for u in d.uses)
                raise ConfigError(
                    f"{keys}: got {got}, so {d.what} ({d.formula}) = {_fmt_big(value)}; allowed: "
                    f"values whose {d.what} is {d.constraint.describe()}"
                )

    def _check_fields(self) -> None:
        """Cross-field rules; override and call ``self._fail``."""

    def _fail(self, name: str, value: object, allowed: str) -> None:
        prefix = getattr(self, "_error_prefix", "")
        raise ConfigError(f"{prefix}{name}: got {_fmt(value)}; allowed: {allowed}")

    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]

    @classmethod
    def from_dict(cls, mapping: Mapping[str, Any] | None, *, prefix: str = "") -> Self:
        """Build from a TOML table; unknown keys and bad values raise ConfigError."""
        mapping = dict(mapping or {})
        names = cls.field_names()
        for key in mapping:
            if key not in names:
                raise ConfigError(
                    f"{prefix}{key}: unknown key{suggest(key, names)}; allowed: {', '.join(names)}"
                )
        obj = cls.__new__(cls)
        object.__setattr__(obj, "_error_prefix", prefix)
        kwargs = {}
        for f in dataclasses.fields(cls):
            if f.name in mapping:
                value = mapping[f.name]
                if isinstance(value, list):
                    value = tuple(value)
                kwargs[f.name] = value
            elif f.default is not dataclasses.MISSING:
                kwargs[f.name] = f.default
            else:  # pragma: no cover - every field has a default
                raise ConfigError(f"{prefix}{f.name}: missing")
        for k, v in kwargs.items():
            object.__setattr__(obj, k, v)
        obj.__post_init__()
        return obj

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML-able values (tuples become lists)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    def replace(self, **changes: Any) -> Self:
        return dataclasses.replace(self, **changes)

    @classmethod
    def help_table(cls) -> list[tuple[str, str, str, str]]:
        """(name, default, allowed, help) rows, for docs and ``--help``."""
        rows = []
        for f in dataclasses.fields(cls):
            c = f.metadata.get("constraint")
            rows.append(
                (f.name, _fmt(f.default), c.describe() if c else "", f.metadata.get("help", ""))
            )
        return rows
