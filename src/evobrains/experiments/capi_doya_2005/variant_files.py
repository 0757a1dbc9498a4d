"""Capi & Doya's search variants as files: ``variants/<name>.toml`` (package data), or a file
of a user's own in the same form (``evobrains reproduce capi-doya-2005 --variant-file PATH``).

A variant file is TOML with these keys (every one but ``note`` optional):

- ``note``: one line, what the variant is (the report and ``evobrains variants`` say it);
- ``overrides``: ``KEY=VALUE`` strings, as ``evobrains run --set`` takes them, for every arm;
- ``[brains]``: per brain (``ffnn``, ``grnn``, ``lrnn``), a list for that brain's arms, after
  ``overrides``;
- ``[environments]``: per environment (``fixed``, ``changing``, ``2tactile``), a list for that
  environment's arms, last (of two settings of a key, the later one counts);
- ``members``: a portfolio instead (none of the three above): the study's variants it runs
  apart on every arm and seed, one reported per seed (``portfolio.py``);
- ``episodes``: episodes a run as counted, for a search whose config does not decide its count
  (GAOT's lazy evaluation scores only the rows that changed).

A variant's name is its file's name without ``.toml``. The study's variants and their records
are listed in docs/forks.md.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

from ...config import parse_override
from ...evolution import ALGORITHMS, QualityDiversity
from ...params import ConfigError, suggest

__all__ = ["FOLDER", "Variant", "parse_variant", "read_variant", "study_names", "study_variant"]

FOLDER = Path(__file__).with_name("variants")
BRAINS = ("ffnn", "grnn", "lrnn")
ENVIRONMENTS = ("fixed", "changing", "2tactile")
KEYS = ("note", "overrides", "brains", "environments", "members", "episodes")


@dataclass(frozen=True)
class Variant:
    """One variant: what its file holds (``record`` gives the file's keys back)."""

    name: str
    note: str
    overrides: tuple[str, ...] = ()
    brains: dict[str, tuple[str, ...]] = field(default_factory=dict)
    environments: dict[str, tuple[str, ...]] = field(default_factory=dict)
    members: tuple[str, ...] = ()
    episodes: int | None = None

    def record(self) -> dict[str, Any]:
        """The variant as its file's keys (JSON and TOML alike), empty ones left out."""
        out: dict[str, Any] = {"note": self.note}
        for key in ("overrides", "members"):
            if getattr(self, key):
                out[key] = list(getattr(self, key))
        for key in ("brains", "environments"):
            if getattr(self, key):
                out[key] = {k: list(v) for k, v in getattr(self, key).items()}
        if self.episodes is not None:
            out["episodes"] = self.episodes
        return out

    def arm_overrides(self, brain: str, environment: str) -> tuple[str, ...]:
        """An arm's overrides from this variant: every arm's, its brain's, its environment's."""
        brain_own, env_own = self.brains.get(brain, ()), self.environments.get(environment, ())
        return (*self.overrides, *brain_own, *env_own)

    @property
    def archive(self) -> bool:
        """Whether it searches with a quality-diversity archive (MAP-Elites, CMA-ME): the report
        then reads each seed's level, its layout's ceiling and confirmation episodes."""
        if self.members:
            return all(study_variant(m).archive for m in self.members)
        algorithm = None
        lists = (self.overrides, *self.brains.values(), *self.environments.values())
        for text in (text for overrides in lists for text in overrides):
            path, value = parse_override(text)
            if path == ["algorithm"]:
                algorithm = value
        cls = ALGORITHMS.get(algorithm, (None, None))[1] if algorithm else None
        return isinstance(cls, type) and issubclass(cls, QualityDiversity)


def _fail(where: str, key: str, value: Any, allowed: str) -> ConfigError:
    return ConfigError(f"variant file {where}: {key}: got {value!r}; allowed: {allowed}")


def _strings(where: str, key: str, value: Any) -> tuple[str, ...]:
    """A list of ``KEY=VALUE`` strings (each parsed as ``--set`` parses it)."""
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise _fail(where, key, value, 'a list of "KEY=VALUE" strings')
    for k, text in enumerate(value):
        try:
            parse_override(text)
        except ConfigError:
            raise _fail(where, f"{key}[{k}]", text, '"KEY=VALUE" or "section.key=VALUE"') from None
    return tuple(value)


def _table(where: str, key: str, value: Any, names: tuple[str, ...]) -> dict[str, tuple]:
    if not isinstance(value, dict):
        raise _fail(where, key, value, f"a table of lists keyed by {', '.join(names)}")
    for name in value:
        if name not in names:
            raise _fail(where, key, name, f"keys {', '.join(names)}{suggest(name, list(names))}")
    return {name: _strings(where, f"{key}.{name}", value[name]) for name in names if name in value}


def parse_variant(data: dict[str, Any], name: str, where: str) -> Variant:
    """A variant from a file's keys, each checked: one clear error naming the key, the value
    and what is allowed. ``where`` names the file in the error."""
    for key in data:
        if key not in KEYS:
            raise _fail(where, "key", key, f"{', '.join(KEYS)}{suggest(key, list(KEYS))}")
    note = data.get("note")
    if not isinstance(note, str) or not note.strip() or "\n" in note:
        raise _fail(where, "note", note, "one line of text, what the variant is")
    episodes = data.get("episodes")
    if episodes is not None and (not isinstance(episodes, int) or episodes < 1):
        raise _fail(where, "episodes", episodes, "an integer >= 1 (episodes a run, as counted)")
    members = data.get("members", [])
    if members:
        own = [k for k in ("overrides", "brains", "environments") if data.get(k)]
        if own:
            allowed = "none in a portfolio (its members' own overrides make its runs)"
            raise _fail(where, own[0], data[own[0]], allowed)
        names = [n for n in study_names() if "members" not in _study_data(n)]
        if not isinstance(members, list) or not members or any(m not in names for m in members):
            allowed = f"a list of the study's variants that are not portfolios ({', '.join(names)})"
            raise _fail(where, "members", members, allowed)
        return Variant(name, note, members=tuple(members), episodes=episodes)
    return Variant(
        name,
        note,
        overrides=_strings(where, "overrides", data.get("overrides", [])),
        brains=_table(where, "brains", data.get("brains", {}), BRAINS),
        environments=_table(where, "environments", data.get("environments", {}), ENVIRONMENTS),
        episodes=episodes,
    )


def read_variant(path: Path, where: str | None = None) -> Variant:
    """The variant in the TOML file ``path``, named by the file's stem."""
    where = where or str(path)
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as e:
        allowed = f"a readable .toml file ({e.strerror})"
        raise ConfigError(f"--variant-file: got {where!r}; allowed: {allowed}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ConfigError(f"variant file {where}: not TOML ({e})") from None
    return parse_variant(data, Path(path).stem, where)


@cache
def study_names() -> tuple[str, ...]:
    """The study's variants, by name (its variants folder)."""
    return tuple(sorted(p.stem for p in FOLDER.glob("*.toml")))


@cache
def _study_data(name: str) -> dict[str, Any]:
    return tomllib.loads((FOLDER / f"{name}.toml").read_text(encoding="utf-8"))


@cache
def study_variant(name: str) -> Variant:
    """One of the study's variants (a name of :func:`study_names`)."""
    return parse_variant(_study_data(name), name, f"{name}.toml")
