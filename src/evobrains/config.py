"""Typed run configs: TOML presets and files, ``--set`` overrides, validation.

A config file is TOML. Top-level keys are the run's own settings (:class:`RunSettings`);
tables are sections: the algorithm's (``[gaot]`` or ``[steady_state]``), ``[evaluation]``,
and the task's (for example ``[world]`` and ``[brain]`` for ``task = "foraging"``)::

    task = "function"
    description = "GAOT's 1-D demo"
    population = 80
    generations = 30

    [function]
    name = "gaot_demo"

``task = "arm"`` is an active-learning run of the robot arm (Zhang et al., sec. 2), not a
search: its top-level keys are :class:`ArmRunSettings` (the method instead of an algorithm)
and its tables ``[arm]``, ``[active]`` and ``[mlp]`` (:class:`ArmConfig`).

A file may start from a preset with ``extends = "preset-name"``; its tables merge key by key.
``--set key=value`` overrides a top-level key, ``--set section.key=value`` a table's key;
values are TOML (``--set gaot.heuristic_xover=[2,3]``), else taken as strings.

Every error is one :class:`~evobrains.params.ConfigError` line naming the key.
"""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w

from .active import METHODS, ActiveParams
from .brains.mlp import MLPParams
from .evolution import ALGORITHMS
from .params import Boolean, ConfigError, Interval, Options, Params, Text, param, suggest
from .tasks import TASKS, ProblemSpec
from .worlds.arm import ArmParams

__all__ = [
    "ARM_TASK",
    "ArmConfig",
    "ArmRunSettings",
    "Config",
    "RunSettings",
    "EvaluationParams",
    "load_config",
    "config_from_dict",
    "preset_names",
    "preset_path",
    "parse_override",
]


@dataclass(frozen=True)
class RunSettings(Params):
    task: str = param(
        "function",
        Text(),
        "what is evolved: function, foraging, transport (arm: an active-learning run, below)",
    )
    description: str = param("", Text(), "one line shown by `evobrains presets`")
    seed: int = param(0, Interval(int, 0, 2**63 - 1), "the run seed: every stream derives from it")
    population: int = param(500, Interval(int, 2, 1_000_000), "individuals per generation")
    generations: int = param(100, Interval(int, 1, 1_000_000), "generations (GAOT's maxGen)")
    algorithm: str = param("gaot", Options(tuple(ALGORITHMS)), "the evolutionary algorithm")
    checkpoint_every: int = param(10, Interval(int, 1, None), "generations between checkpoints")
    checkpoint_min_s: float = param(
        1.0,
        Interval(float, 0, None),
        "seconds of wall time at least between two checkpoints (each still at a multiple of "
        "checkpoint_every; the last generation, a stop and an interrupt always write one); "
        "0: every checkpoint_every generations",
    )
    traces: bool = param(
        True, Boolean(), "build the run report (figures of the best individual) at the end"
    )


@dataclass(frozen=True)
class EvaluationParams(Params):
    episodes: int = param(1, Interval(int, 1, 10_000), "episodes averaged per evaluation")
    backend: str = param("local", Options(("local", "ray")), "where evaluations run")
    threads: int = param(0, Interval(int, 0, 4096), "local: numba threads; 0 = all cores")
    address: str = param("", Text(), "ray: cluster address ('auto', HOST:PORT); '' = local")
    workers: int = param(0, Interval(int, 0, 100_000), "ray: workers; 0 = one per CPU")
    chunk_size: int = param(0, Interval(int, 0, None), "rows per task; 0 = sized automatically")
    task_timeout_s: float = param(
        600.0,
        Interval(float, 0, None, closed="neither"),
        "ray: seconds before a chunk is retried elsewhere",
    )
    max_retries: int = param(3, Interval(int, 0, 100), "ray: retries of a lost chunk")
    select_top: int = param(
        0,
        Interval(int, 0, 100_000),
        "archive algorithms: re-score the k fittest elites on held-out selection episodes "
        "and report the best of them (0: the algorithm's own best)",
    )
    select_episodes: int = param(
        20, Interval(int, 1, 10_000), "episodes of that selection (never the test episodes)"
    )
    select_gate: str = param(
        "",
        Text(),
        "a behaviour descriptor of the task ('': none): candidates whose value, pooled over "
        "the selection episodes, reaches select_gate_min come first (fittest of them "
        "reported; the fittest of all if none reaches it)",
    )
    select_gate_min: float = param(0.9, Interval(float, 0, 1), "the gate's minimum value")
    select_world: str = param(
        "search",
        Options(("search", "test")),
        "the world of the selection episodes: 'search', the search's own (its training "
        "tables, as they are at its end); 'test', the world the run is tested in (still "
        "never the test episodes)",
    )


_TOP = RunSettings.field_names()


@dataclass(frozen=True)
class Config:
    """A validated config: the run's settings, the algorithm's and evaluation's params, and
    the task's sections (name -> params)."""

    run: RunSettings
    algorithm: Params
    evaluation: EvaluationParams
    sections: dict[str, Params]
    name: str = ""

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = dict(self.run.to_dict())
        out[self.run.algorithm] = self.algorithm.to_dict()
        out["evaluation"] = self.evaluation.to_dict()
        for k, v in self.sections.items():
            out[k] = v.to_dict()
        return out

    def to_toml(self) -> str:
        return _resolved_toml(self.to_dict(), self.name)

    def problem_spec(self, *, training: bool = False, generation: int | None = None) -> ProblemSpec:
        """The problem's plain data: the test world, or with ``training`` the world of the
        search's own evaluations at ``generation`` (its task's training tables applied from
        the generation they start at; None: the run's last generation)."""
        return ProblemSpec(
            self.run.task,
            {k: v.to_dict() for k, v in self.sections.items()},
            self.run.seed,
            training,
            generation,
        )

    def with_run(self, **changes: Any) -> Config:
        return Config(
            self.run.replace(**changes), self.algorithm, self.evaluation, self.sections, self.name
        )


def _resolved_toml(data: dict[str, Any], name: str) -> str:
    head = f"# evobrains run config (fully resolved){' from ' + name if name else ''}\n"
    return head + tomli_w.dumps(data)


ARM_TASK = "arm"  # the task of an active-learning run (ArmConfig), beside the TASKS searched


@dataclass(frozen=True)
class ArmRunSettings(Params):
    """The top-level keys of an arm run (``task = "arm"``)."""

    task: str = param(ARM_TASK, Options((ARM_TASK,)), "an active-learning run of the robot arm")
    description: str = param("", Text(), "one line shown by `evobrains presets`")
    seed: int = param(0, Interval(int, 0, 2**63 - 1), "the run seed: every stream derives from it")
    method: str = param(
        "active",
        Options(tuple(METHODS)),
        "where examples come from and how they are chosen: active (GA children, largest "
        "error), generate (GA children, at random), pool (the grid targets, largest error), "
        "passive (the grid targets, at random)",
    )
    checkpoint_every: int = param(10, Interval(int, 1, None), "rounds between checkpoints")


_ARM_TABLES: dict[str, type[Params]] = {"arm": ArmParams, "active": ActiveParams, "mlp": MLPParams}


@dataclass(frozen=True)
class ArmConfig:
    """A validated arm run: its settings, the arm, the loop's and the network's params."""

    run: ArmRunSettings
    arm: ArmParams
    active: ActiveParams
    mlp: MLPParams
    name: str = ""

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = dict(self.run.to_dict())
        out.update(arm=self.arm.to_dict(), active=self.active.to_dict(), mlp=self.mlp.to_dict())
        return out

    def to_toml(self) -> str:
        return _resolved_toml(self.to_dict(), self.name)

    def with_run(self, **changes: Any) -> ArmConfig:
        return ArmConfig(self.run.replace(**changes), self.arm, self.active, self.mlp, self.name)


def _arm_config_from_dict(data: Mapping[str, Any], name: str) -> ArmConfig:
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    top = {k: v for k, v in data.items() if not isinstance(v, dict)}
    run = ArmRunSettings.from_dict(top)
    for key in tables:
        if key not in _ARM_TABLES:
            raise ConfigError(
                f"{key}: unknown table{suggest(key, list(_ARM_TABLES))}; allowed tables for "
                f"task {ARM_TASK!r}: {', '.join(_ARM_TABLES)}"
            )
    built = {k: cls.from_dict(tables.get(k), prefix=f"{k}.") for k, cls in _ARM_TABLES.items()}
    arm, active = built["arm"], built["active"]
    if active.budget > arm.grid_n**3:
        raise ConfigError(
            f"active.budget: got {active.budget}; allowed: at most {arm.grid_n**3} "
            f"(the targets of a {arm.grid_n}-cell grid)"
        )
    if max(active.start) >= arm.grid_n:
        raise ConfigError(
            f"active.start: got {list(active.start)}; allowed: each in 0..{arm.grid_n - 1}"
        )
    return ArmConfig(run, arm, active, built["mlp"], name)


# -- presets -------------------------------------------------------------------------------


def _preset_dir() -> Any:
    return resources.files("evobrains") / "presets"


def preset_names() -> list[str]:
    return sorted(p.name[:-5] for p in _preset_dir().iterdir() if p.name.endswith(".toml"))


def preset_path(name: str) -> Any:
    names = preset_names()
    if name not in names:
        raise ConfigError(
            f"preset: got {name!r}{suggest(name, names)}; allowed: {', '.join(names)} "
            "or a path to a .toml file"
        )
    return _preset_dir() / f"{name}.toml"


def _read_toml(source: Any, what: str) -> dict[str, Any]:
    try:
        text = source.read_text(encoding="utf-8")
    except OSError as e:
        raise ConfigError(f"{what}: cannot read ({e.strerror or e})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{what}: not valid TOML ({e})") from None


def _merge(base: dict[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in top.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _resolve_extends(data: dict[str, Any], what: str, depth: int = 0) -> dict[str, Any]:
    parent = data.pop("extends", None)
    if parent is None:
        return data
    if not isinstance(parent, str):
        raise ConfigError(f"extends: got {parent!r}; allowed: a preset name")
    if depth > 8:
        raise ConfigError(f"extends: chain too deep at {parent!r} (a cycle?)")
    base = _resolve_extends(_read_toml(preset_path(parent), f"preset {parent}"), parent, depth + 1)
    if "algorithm" in data and data["algorithm"] != base.get("algorithm", "gaot"):
        base = _drop_other_algorithms(base, data["algorithm"])
    return _merge(base, data)


def _drop_other_algorithms(data: dict[str, Any], algorithm: Any) -> dict[str, Any]:
    """The tables of other algorithms go when a child file or ``--set algorithm=`` picks a new
    one: the parent's ``[gaot]`` settings mean nothing to ``map_elites``. A table of another
    algorithm written beside the choice itself is still an error (config_from_dict)."""
    return {k: v for k, v in data.items() if k not in ALGORITHMS or k == algorithm}


def parse_override(text: str) -> tuple[list[str], Any]:
    """``'gaot.selection_q=0.1'`` -> (['gaot', 'selection_q'], 0.1)."""
    if "=" not in text:
        raise ConfigError(f"--set: got {text!r}; allowed: key=value or section.key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key or any(not part.isidentifier() for part in key.split(".")):
        raise ConfigError(f"--set: got key {key!r}; allowed: key or section.key")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key.split("."), value


def _apply_overrides(data: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    data = copy.deepcopy(data)
    for text in overrides:
        path, value = parse_override(text)
        node = data
        for part in path[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {'.'.join(path)}: {part} is not a table")
        node[path[-1]] = value
    return data


# -- validation ----------------------------------------------------------------------------


def config_from_dict(data: Mapping[str, Any], *, name: str = "") -> Config | ArmConfig:
    """Validate a config mapping (already merged); every problem is one ConfigError. An arm
    run (``task = "arm"``) gives an :class:`ArmConfig`, any other task a :class:`Config`."""
    data = dict(data)
    if data.get("task") == ARM_TASK:
        return _arm_config_from_dict(data, name)
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    top = {k: v for k, v in data.items() if not isinstance(v, dict)}
    run = RunSettings.from_dict(top)
    if run.task not in TASKS:
        tasks = [*TASKS, ARM_TASK]
        raise ConfigError(
            f"task: got {run.task!r}{suggest(run.task, tasks)}; allowed: {', '.join(tasks)}"
        )
    task = TASKS[run.task]
    algo_params_cls = ALGORITHMS[run.algorithm][0]
    allowed = {run.algorithm: algo_params_cls, "evaluation": EvaluationParams, **task.sections}
    for key in tables:
        if key not in allowed:
            other = " (a table of another algorithm)" if key in ALGORITHMS else ""
            raise ConfigError(
                f"{key}: unknown table{other}{suggest(key, list(allowed) + _TOP)}; "
                f"allowed tables for task {run.task!r}: {', '.join(allowed)}"
            )
    built = {k: cls.from_dict(tables.get(k), prefix=f"{k}.") for k, cls in allowed.items()}
    built[run.algorithm].check_derived(**run.to_dict())  # what reads the run's population
    sections = {k: built[k] for k in task.sections}
    config = Config(run, built[run.algorithm], built["evaluation"], sections, name)
    task.check(config)
    return config


def load_config(
    source: str | Path,
    overrides: Iterable[str] = (),
    *,
    seed: int | None = None,
) -> Config | ArmConfig:
    """A preset name or a TOML path, with ``--set`` overrides and an optional seed."""
    path = Path(source)
    if str(source).endswith(".toml") or path.exists():
        if not path.is_file():
            raise ConfigError(f"config: got {str(source)!r}; allowed: an existing .toml file")
        data, name = _read_toml(path, str(source)), path.stem
    else:
        data, name = _read_toml(preset_path(str(source)), f"preset {source}"), str(source)
    data = _resolve_extends(data, name)
    overrides = list(overrides)
    picked = [value for path, value in map(parse_override, overrides) if path == ["algorithm"]]
    if picked and picked[-1] != data.get("algorithm", "gaot"):
        data = _drop_other_algorithms(data, picked[-1])
    data = _apply_overrides(data, overrides)
    if seed is not None:
        data["seed"] = seed
    return config_from_dict(data, name=name)


def reference_markdown() -> str:
    """Every config key of every table, with default, allowed values and help (docs/config.md)."""

    def table(title: str, cls: type[Params]) -> list[str]:
        rows = [
            f"### {title}",
            "",
            "| key | default | allowed | meaning |",
            "| --- | --- | --- | --- |",
        ]
        for name, default, allowed, help_ in cls.help_table():
            rows.append(f"| `{name}` | `{default}` | {allowed} | {help_} |")
        rows.append("")
        for d in cls.derived:
            rows.append(f"- derived: {d.what}, `{d.formula}`: {d.constraint.describe()}")
        return [*rows, ""] if cls.derived else rows

    out = [
        "# Config reference",
        "",
        "Generated by `python -m evobrains.config`; `tests/test_docs.py` keeps it current.",
        "",
        "## Top level",
        "",
    ]
    out += table("run settings (top-level keys)", RunSettings)
    out += ["## Algorithms", ""]
    for name, (cls, _) in ALGORITHMS.items():
        out += table(f"[{name}]", cls)
    out += ["## Evaluation", ""] + table("[evaluation]", EvaluationParams)
    out += ["## Tasks", ""]
    for task in TASKS.values():
        out += [f"Task `{task.name}`: {task.summary}.", ""]
        for section, cls in task.sections.items():
            out += table(f"[{section}] (task {task.name})", cls)
    out += [
        f"Task `{ARM_TASK}`: an active-learning run of the robot arm (Zhang et al., sec. 2; "
        "docs/zhang-arm.md): no algorithm, population or `[evaluation]`; its top-level keys "
        "and tables are these.",
        "",
    ]
    out += table(f"run settings (task {ARM_TASK})", ArmRunSettings)
    for section, cls in _ARM_TABLES.items():
        out += table(f"[{section}] (task {ARM_TASK})", cls)
    return "\n".join(out)


if __name__ == "__main__":  # pragma: no cover
    print(reference_markdown())
