"""Claims registries and the generic evaluator that turns a study's measurements into verdicts.

A study keeps its claims as data (``claims.toml`` beside its code): for each claim its id, the
paper's sentence and section, the unit of replication, what it samples, and a list of
conditions. A claim holds when every condition holds. Each condition is one of:

``threshold``
    a measurement (``value``, optionally reduced ``of`` = mean | median | min | max over its
    units) against a number: ``op`` one of >=, >, <=, <.
``compare``
    two measurements (``a`` ``op`` ``b``), each optionally reduced ``of`` the same way.
``mann_whitney_greater``
    A > B across independent units (seeds): one-sided Mann-Whitney U, p < ``alpha``; with the
    common-language effect size (the probability that a unit of A beats one of B) and a
    bootstrap interval of the difference of means beside it.
``wilcoxon_greater``
    A > B over paired units (the same seeds): one-sided Wilcoxon signed-rank, p < ``alpha``.
``count``
    the share of units at which every ``where`` entry (value, op, threshold) holds, at least
    ``share``; with an exact (Clopper-Pearson) 95 % interval of that share over units.

Every condition carries ``source``: ``"paper"`` with the ``quote`` its threshold comes from,
or ``"ours"`` with the ``reason``. A claim's source is ``"paper"`` only when all its conditions'
are. The verdict of each claim records the rule in words with its numbers, the source and
the registry's sha256, so a reader can tell what decided it and a changed rule shows.

A claim whose measurements are not all there (arms not run, seeds unfinished) is not judged:
:func:`judge` names it among the unmeasured.
"""

from __future__ import annotations

import hashlib
import operator
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..params import ConfigError
from .claims import Claim
from .statistics import (
    POWER_GRID,
    clopper_pearson,
    effect_size,
    mann_whitney_greater,
    seeds_for_power,
    wilcoxon_greater,
)

__all__ = [
    "Condition",
    "ClaimSpec",
    "Registry",
    "SeedSet",
    "load_registry",
    "judge",
]

OPS: dict[str, Callable[[float, float], bool]] = {
    ">=": operator.ge,
    ">": operator.gt,
    "<=": operator.le,
    "<": operator.lt,
}
REDUCERS: dict[str, Callable[[np.ndarray], float]] = {
    "mean": lambda v: float(np.mean(v)),
    "median": lambda v: float(np.median(v)),
    "min": lambda v: float(np.min(v)),
    "max": lambda v: float(np.max(v)),
}
TESTS = ("threshold", "compare", "mann_whitney_greater", "wilcoxon_greater", "count")
SOURCES = ("paper", "ours")
#: the keys each test reads, beside test, source and quote / reason
_KEYS = {
    "threshold": {"value", "op", "threshold", "of"},
    "compare": {"a", "op", "b", "of"},
    "mann_whitney_greater": {"a", "b", "alpha"},
    "wilcoxon_greater": {"a", "b", "alpha"},
    "count": {"where", "share"},
}
_REQUIRED = {
    "threshold": {"value", "op", "threshold"},
    "compare": {"a", "op", "b"},
    "mann_whitney_greater": {"a", "b", "alpha"},
    "wilcoxon_greater": {"a", "b", "alpha"},
    "count": {"where", "share"},
}


@dataclass(frozen=True)
class Condition:
    """One condition of a claim (module docstring); ``spec`` is its registry table."""

    spec: Mapping[str, Any]

    @property
    def test(self) -> str:
        return self.spec["test"]

    @property
    def source(self) -> str:
        return self.spec["source"]

    def names(self) -> list[str]:
        """The measurements it reads."""
        if self.test == "threshold":
            return [self.spec["value"]]
        if self.test == "count":
            return [w["value"] for w in self.spec["where"]]
        return [self.spec["a"], self.spec["b"]]


@dataclass(frozen=True)
class ClaimSpec:
    id: str
    statement: str
    paper: str
    section: str
    unit: str
    sample: Mapping[str, str]
    conditions: tuple[Condition, ...]
    #: measurements reported beside the verdict; they decide nothing
    shows: tuple[str, ...] = ()

    @property
    def source(self) -> str:
        return "paper" if all(c.source == "paper" for c in self.conditions) else "ours"

    def names(self) -> list[str]:
        return [n for c in self.conditions for n in c.names()]


@dataclass(frozen=True)
class SeedSet:
    first: int
    count: int
    role: str

    @property
    def seeds(self) -> list[int]:
        return list(range(self.first, self.first + self.count))


@dataclass(frozen=True)
class Registry:
    study: str
    claims: tuple[ClaimSpec, ...]
    seed_sets: Mapping[str, SeedSet]
    sha256: str
    path: str

    def claim(self, claim_id: str) -> ClaimSpec:
        for c in self.claims:
            if c.id == claim_id:
                return c
        raise KeyError(claim_id)

    def seed_set_of(self, seeds: list[int]) -> str:
        """The name of the seed set that holds all of ``seeds``, or 'other'."""
        for name, s in self.seed_sets.items():
            if seeds and set(seeds) <= set(s.seeds):
                return name
        return "other"


def _fail(path: Path, where: str, got: Any, allowed: str) -> ConfigError:
    return ConfigError(f"{path.name}: {where}: got {got!r}; allowed: {allowed}")


def _condition(path: Path, where: str, spec: Mapping[str, Any]) -> Condition:
    test = spec.get("test")
    if test not in TESTS:
        raise _fail(path, f"{where}.test", test, ", ".join(TESTS))
    if spec.get("source") not in SOURCES:
        raise _fail(path, f"{where}.source", spec.get("source"), "paper, ours")
    why = "quote" if spec["source"] == "paper" else "reason"
    if not isinstance(spec.get(why), str) or not spec[why].strip():
        raise _fail(path, f"{where}.{why}", spec.get(why), f"a {why} for a {spec['source']} rule")
    extra = set(spec) - _KEYS[test] - {"test", "source", why}
    if extra:
        raise _fail(path, where, sorted(extra), f"the keys of a {test} condition")
    missing = _REQUIRED[test] - set(spec)
    if missing:
        raise _fail(path, where, f"no {', '.join(sorted(missing))}", f"{test} needs them")
    if "op" in spec and spec["op"] not in OPS:
        raise _fail(path, f"{where}.op", spec["op"], ", ".join(OPS))
    if "of" in spec and spec["of"] not in REDUCERS:
        raise _fail(path, f"{where}.of", spec["of"], ", ".join(REDUCERS))
    for key in ("threshold", "alpha", "share"):
        if key in spec and (isinstance(spec[key], bool) or not isinstance(spec[key], int | float)):
            raise _fail(path, f"{where}.{key}", spec[key], "a number")
    if test == "count":
        for k, w in enumerate(spec["where"]):
            if set(w) != {"value", "op", "threshold"} or w["op"] not in OPS:
                raise _fail(path, f"{where}.where[{k}]", w, "{value, op (>=, >, <=, <), threshold}")
    return Condition(dict(spec))


def load_registry(path: str | Path) -> Registry:
    """Read and check a claims registry; one clear error naming the entry and the field."""
    path = Path(path)
    raw = path.read_bytes()
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise ConfigError(f"{path.name}: not a readable TOML file ({e})") from None
    claims, seen = [], set()
    for k, c in enumerate(data.get("claim", [])):
        where = f"claim[{k}]"
        for key in ("id", "statement", "paper", "section", "unit"):
            if not isinstance(c.get(key), str) or not c[key]:
                raise _fail(path, f"{where}.{key}", c.get(key), "a non-empty string")
        if c["id"] in seen:
            raise _fail(path, f"{where}.id", c["id"], "an id used once")
        seen.add(c["id"])
        conds = c.get("condition") or []
        if not conds:
            raise _fail(path, f"{where}.condition", conds, "at least one condition")
        sample = c.get("sample", {})
        if not isinstance(sample, dict) or not sample:
            raise _fail(path, f"{where}.sample", sample, "a table of readings and what they read")
        shows = c.get("shows", [])
        if not isinstance(shows, list) or not all(isinstance(n, str) for n in shows):
            raise _fail(path, f"{where}.shows", shows, "a list of measurement names")
        claims.append(
            ClaimSpec(
                c["id"],
                c["statement"],
                c["paper"],
                c["section"],
                c["unit"],
                dict(sample),
                tuple(
                    _condition(path, f"{c['id']}.condition[{j}]", s) for j, s in enumerate(conds)
                ),
                tuple(shows),
            )
        )
    if not claims:
        raise _fail(path, "claim", [], "at least one claim")
    sets = {
        name: SeedSet(int(s["first"]), int(s["count"]), str(s.get("role", "")))
        for name, s in data.get("seeds", {}).items()
    }
    return Registry(
        str(data.get("study", "")), tuple(claims), sets, hashlib.sha256(raw).hexdigest(), str(path)
    )


def _array(m: Mapping[str, Any], name: str) -> np.ndarray:
    return np.asarray(m[name], dtype=np.float64).reshape(-1)


def _value(m: Mapping[str, Any], name: str, of: str | None) -> float:
    v = _array(m, name)
    if of is None:
        if v.size != 1:
            raise ValueError(f"measurement {name!r}: {v.size} values; the rule needs one or 'of'")
        return float(v[0])
    v = v[~np.isnan(v)]
    return REDUCERS[of](v) if v.size else float("nan")


def _fmt(x: float) -> str:
    return f"{x:.3g}" if isinstance(x, float) else str(x)


def _of(name: str, of: str | None) -> str:
    return f"{of}({name})" if of else name


def _evaluate(cond: Condition, m: Mapping[str, Any]) -> dict[str, Any]:
    """One condition's outcome: passed, the rule in words with its numbers, what it read."""
    s = cond.spec
    out: dict[str, Any] = {"test": s["test"], "source": s["source"]}
    out["why"] = s.get("quote") or s.get("reason")
    if s["test"] == "threshold":
        v = _value(m, s["value"], s.get("of"))
        out.update(value=v, threshold=s["threshold"], passed=bool(OPS[s["op"]](v, s["threshold"])))
        out["rule"] = f"{_of(s['value'], s.get('of'))} {s['op']} {s['threshold']}"
    elif s["test"] == "compare":
        va, vb = _value(m, s["a"], s.get("of")), _value(m, s["b"], s.get("of"))
        out.update(a=va, b=vb, passed=bool(OPS[s["op"]](va, vb)))
        out["rule"] = f"{_of(s['a'], s.get('of'))} {s['op']} {_of(s['b'], s.get('of'))}"
    elif s["test"] in ("mann_whitney_greater", "wilcoxon_greater"):
        a, b = _array(m, s["a"]), _array(m, s["b"])
        p = (
            mann_whitney_greater(a, b)["p_greater"]
            if s["test"] == "mann_whitney_greater"
            else (wilcoxon_greater(a, b))
        )
        out.update(p=float(p), alpha=s["alpha"], n_a=int(a.size), n_b=int(b.size))
        out.update(effect_size(a, b), passed=bool(p < s["alpha"]))
        if not out["passed"] and s["test"] == "mann_whitney_greater":
            # how many seeds would decide it: an answer in place of "not shown"
            out["units_for_80pct_power"] = seeds_for_power(a, b, alpha=s["alpha"])
        kind = "Mann-Whitney U" if s["test"] == "mann_whitney_greater" else "Wilcoxon signed-rank"
        out["rule"] = f"{s['a']} > {s['b']} ({kind}, one-sided p < {s['alpha']})"
    else:  # count
        at = np.ones(_array(m, s["where"][0]["value"]).size, dtype=bool)
        for w in s["where"]:
            at &= OPS[w["op"]](_array(m, w["value"]), w["threshold"])
        k, n = int(at.sum()), int(at.size)
        lo, hi = clopper_pearson(k, n)
        out.update(count=k, units=n, share=k / n if n else float("nan"), low=lo, high=hi)
        out["passed"] = bool(n and k / n >= s["share"])
        terms = " and ".join(f"{w['value']} {w['op']} {w['threshold']}" for w in s["where"])
        out["rule"] = f"share of units with {terms} >= {s['share']}"
    return out


def _decisive(o: dict[str, Any]) -> Any:
    """The number an outcome turns on: p, the count, the value, or the two sides."""
    if "p" in o:
        return o["p"]
    if "count" in o:
        return [o["count"], o["units"]]
    if "threshold" in o:
        return o["value"]
    return [o["a"], o["b"]]


def _outcome_words(o: dict[str, Any]) -> str:
    if "p" in o:
        power = ""
        if "units_for_80pct_power" in o:
            n = o["units_for_80pct_power"]
            power = (
                f", 80 % power at {n} units a side"
                if n
                else f", not at 80 % power even with {POWER_GRID[-1]} units a side"
            )
        return (
            f"p {_fmt(o['p'])}, A12 {_fmt(o['a12'])}, difference of means {_fmt(o['diff'])} "
            f"[{_fmt(o['low'])}, {_fmt(o['high'])}]{power}"
        )
    if "count" in o:
        return f"{o['count']} of {o['units']}, share interval [{_fmt(o['low'])}, {_fmt(o['high'])}]"
    if "threshold" in o:
        return _fmt(o["value"])
    return f"{_fmt(o['a'])} vs {_fmt(o['b'])}"


def judge(
    registry: Registry, measurements: Mapping[str, Any], *, reading: str
) -> tuple[list[Claim], list[str]]:
    """Verdicts of every claim whose measurements are all there, and the ids of the others.

    ``reading`` names the entry of each claim's ``sample`` that says what the measurements
    are under this study's search (the Capi & Doya study: 'population' or 'archive')."""
    out, missing = [], []
    for spec in registry.claims:
        if not all(n in measurements for n in spec.names()):
            missing.append(spec.id)
            continue
        outcomes = [_evaluate(c, measurements) for c in spec.conditions]
        sample = spec.sample.get(reading) or next(iter(spec.sample.values()))
        shown = [n for n in (*spec.names(), *spec.shows) if n in measurements]
        words = "; ".join(f"{o['rule']} [{o['source']}]: {_outcome_words(o)}" for o in outcomes)
        out.append(
            Claim(
                spec.id,
                f"{spec.statement} ({spec.section})",
                {
                    "paper": spec.paper,
                    "reading": reading,
                    "sample": sample,
                    "conditions": outcomes,
                    **{n: _jsonable(measurements[n]) for n in dict.fromkeys(shown)},
                },
                all(o["passed"] for o in outcomes),
                f"unit: {spec.unit}; {sample}; holds when all of: {words}",
                {o["rule"]: _decisive(o) for o in outcomes},
                rule=" and ".join(o["rule"] for o in outcomes),
                source=spec.source,
                registry_sha256=registry.sha256,
            )
        )
    return out, missing


def _jsonable(v: Any) -> Any:
    a = np.asarray(v, dtype=np.float64)
    return float(a) if a.ndim == 0 else a.tolist()
