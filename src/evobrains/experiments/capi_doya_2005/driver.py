"""Reproduce Capi & Doya (2005): every arm, every figure, every claim, measured.

Method, as the paper's sections 3-5 lay it out:

1. Evolve FFNN, GRNN (Elman) and LRNN controllers with GAOT's GA (population 500, 100
   generations, Table 1) in the fixed environment (sec. 4.1) and in the changing one, where
   food and water swap at T/3 and back at 2T/3 (sec. 4.2); N seeds each.
2. Evolve the LRNN, with FFNN and GRNN as its comparison, with 2 tactile units and no reward
   for the nest (sec. 4.2, end).
3. Re-measure every evolved best controller on fresh episodes, and run the ones evolved at
   50 ms at the hardware's 90 ms control period (sec. 5).
4. Draw Figs. 4-10 and an animation; check the six claims of docs/fidelity.md
   with statistics over seeds; write ``claims.json`` and ``report.html``.

``build_report(out_dir)`` redoes steps 3-4 from the run directories alone.

``variant`` names a variant file (``variants/<name>.toml``, :mod:`.variant_files`): overrides
for every arm, per brain and per environment, or a portfolio's member searches. ``--variant``
offers two (``VARIANTS``): ``"paper"`` (the default), the paper's configuration unchanged, and
``"strong"``, the strongest search measured (the file ``strong-portfolio-long``, recorded by
that name). The study's other variants run by ``--variant-file NAME``, a user's own file by
``--variant-file PATH`` (its contents recorded in ``arguments.json``). The variant is
recorded in ``reproduce.json`` and in the report; docs/forks.md lists the variants' records.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...config import Config, load_config
from ...params import ConfigError, suggest
from ...runs import run_jobs
from ...runs.atomic import atomic_write_json
from ..claims import Claim, write_claims
from .portfolio import choose, member_dir
from .variant_files import FOLDER, Variant, parse_variant, read_variant, study_names, study_variant

__all__ = [
    "ARMS",
    "ALIASES",
    "DEFAULT_SEEDS",
    "QUICK_SEEDS",
    "VARIANTS",
    "reproduce",
    "build_report",
    "planned_runs",
    "read_variant_file",
    "variant_names",
    "variant_table",
]

DEFAULT_SEEDS = 10
QUICK_SEEDS = 2
# --quick: a small budget that still exercises every arm, figure and claim
QUICK_OVERRIDES = ("population=60", "generations=12")
QUICK_STAGE = ("training.from_generation=7",)  # a late training world within the quick budget
EVAL_EPISODES = 20
QUICK_EVAL_EPISODES = 4
QUICK_CONFIRM_EPISODES = 8  # --quick: the confirmation episodes (bars.CONFIRM_EPISODES)
DEFAULT_VARIANT = "paper"
# the variants --variant offers, by the name asked for -> the variant file it runs and records
VARIANTS = {"paper": "paper", "strong": "strong-portfolio-long"}
# a name that runs another file is recorded as that file's, so that a reproduction's directory
# reads (and continues) the same whichever name started it
ALIASES = {name: file for name, file in VARIANTS.items() if name != file}


def variant_names() -> tuple[str, ...]:
    """Every name a reproduction may record or be asked for: the study's files, the aliases."""
    return (*study_names(), *ALIASES)


def resolve_variant(variant: str, record: dict[str, Any] | None = None) -> Variant:
    """The variant ``variant`` names (a file of the study's, or the one an alias points to),
    or, given its ``record`` (a user's file, as ``arguments.json`` holds it), that one; one
    clear error for a name that is none of the study's."""
    if record is not None:
        return parse_variant(record, variant, f"{variant} (as recorded)")
    name = ALIASES.get(variant, variant)
    if name not in study_names():
        allowed = ", ".join([*study_names(), *(f"{a} (= {v})" for a, v in ALIASES.items())])
        raise ConfigError(f"--variant: got {variant!r}; allowed: {allowed}")
    return study_variant(name)


def read_variant_file(arg: str) -> tuple[str, dict[str, Any] | None]:
    """``--variant-file``: the name of one of the study's variants, or a path to a TOML file
    of a user's own (checked: every arm's config loads with it); the variant's name and, for a
    user's file, its record (None: the study's file defines it)."""
    name = ALIASES.get(arg, arg)
    if name in study_names():
        return name, None
    path = Path(arg)
    if path.suffix != ".toml" and not path.exists():
        names = list(variant_names())
        allowed = f"a variant of capi-doya-2005 ({', '.join(names)}) or a path to a .toml file"
        raise ConfigError(f"--variant-file: got {arg!r}{suggest(arg, names)}; allowed: {allowed}")
    variant = read_variant(path, arg)
    if path.resolve() == (FOLDER / path.name).resolve():  # the study's own file, by its path
        return variant.name, None
    if variant.name in variant_names():
        raise ConfigError(
            f"--variant-file: got {arg!r}, whose name {variant.name!r} is one of the study's "
            "variants; allowed: a file of another name (a reproduction records the name)"
        )
    _check_configs(variant, arg)
    return variant.name, variant.record()


def _check_configs(variant: Variant, where: str) -> None:
    """Every arm's config loads with the variant's overrides; an error names the list."""
    for arm in ARMS:
        given = list(arm.overrides)
        for key, more in (
            ("overrides", variant.overrides),
            (f"brains.{arm.brain}", variant.brains.get(arm.brain, ())),
            (f"environments.{arm.environment}", variant.environments.get(arm.environment, ())),
        ):
            given += more
            try:
                load_config(arm.preset, given)
            except ConfigError as e:
                raise ConfigError(f"variant file {where}: {key} (arm {arm.id}): {e}") from None


def archive_search(info: dict[str, Any]) -> bool:
    """Whether a reproduction (its reproduce.json) searched with an archive (MAP-Elites): its
    report reads each seed's level, its layout's ceiling and its confirmation episodes."""
    return resolve_variant(info.get("variant") or DEFAULT_VARIANT, info.get("variant_file")).archive


def episodes_per_run(variant: Variant) -> str:
    """Episodes a run of the changing LRNN spends: as counted (the file's ``episodes``), or
    from its config (an archive search's budget; at least, for GAOT re-evaluating every row);
    a portfolio's, its members' sum."""
    if variant.episodes is not None:
        return f"{variant.episodes:,} (counted, seed 0)"
    if variant.members:
        budgets = [_budget(study_variant(m)) for m in variant.members]
        if any(b is None for b in budgets):
            return "depends on the run"
        word = "at least" if any(b[1] == "at least" for b in budgets) else "about"  # type: ignore[index]
        return f"{word} {sum(b[0] for b in budgets):,}"  # type: ignore[index]
    budget = _budget(variant)
    return "depends on the run" if budget is None else f"{budget[1]} {budget[0]:,}"


def _budget(variant: Variant) -> tuple[int, str] | None:
    arm = next(a for a in ARMS if a.id == "changing-lrnn")
    c = load_config(arm.preset, arm_overrides(arm, variant)).to_dict()
    ev, table = c["evaluation"], c.get(c["algorithm"], {})
    chosen = ev["select_top"] * ev["select_episodes"]  # the held-out selection's episodes
    if variant.archive:
        rows = table.get("initial", 0) + c["generations"] * c["population"]
        return rows * ev["episodes"] + chosen, "about"
    if table.get("reevaluate"):  # every row and the elite, each generation
        rows = c["population"] + (c["population"] + 1) * c["generations"]
        return rows * ev["episodes"] + chosen, "at least"
    return None


def variant_table() -> list[dict[str, str]]:
    """``evobrains variants capi-doya-2005``: each of the study's variants, one row."""
    offered = {file: name for name, file in VARIANTS.items()}
    rows = []
    for name in study_names():
        v = study_variant(name)
        cli = offered.get(name)
        how = f"--variant {cli}" if cli else f"--variant-file {name}"
        rows.append({"name": name, "run": how, "episodes": episodes_per_run(v), "note": v.note})
    return rows


@dataclass(frozen=True)
class Arm:
    id: str
    preset: str
    brain: str  # ffnn, grnn, lrnn (the paper's names)
    environment: str  # fixed, changing, 2tactile
    overrides: tuple[str, ...] = ()


ARMS = (
    Arm("fixed-ffnn", "foraging-ffnn-fixed", "ffnn", "fixed"),
    Arm("fixed-grnn", "foraging-grnn-fixed", "grnn", "fixed"),
    Arm("fixed-lrnn", "foraging-lrnn-fixed", "lrnn", "fixed"),
    Arm("changing-ffnn", "foraging-ffnn-changing", "ffnn", "changing"),
    Arm("changing-grnn", "foraging-grnn-changing", "grnn", "changing"),
    Arm("changing-lrnn", "foraging-lrnn-changing", "lrnn", "changing"),
    Arm(
        "2tactile-ffnn",
        "foraging-lrnn-changing-2tactile",
        "ffnn",
        "2tactile",
        ('brain.name="ffnn"',),
    ),
    Arm(
        "2tactile-grnn",
        "foraging-lrnn-changing-2tactile",
        "grnn",
        "2tactile",
        ('brain.name="grnn"',),
    ),
    Arm("2tactile-lrnn", "foraging-lrnn-changing-2tactile", "lrnn", "2tactile"),
)


def _compare_info(compare: str | None) -> dict[str, Any]:
    """Another reproduction whose searches the report shows beside this one's."""
    if not compare:
        return {}
    path = Path(compare)
    if not (path / "remeasured.json").is_file():
        raise ConfigError(f"--compare: got {compare!r}; allowed: a finished capi-doya-2005 "
                          "reproduction directory (with remeasured.json)")  # fmt: skip
    other = arm_seeds(path)
    return {"compare": str(path.resolve()), "compare_variant": other.get("variant", "paper")}


def arm_overrides(arm: Arm, variant: str | Variant, quick: bool = False) -> list[str]:
    """The overrides of one arm's runs: the arm's own, the variant's (every arm's, its
    brain's, its environment's), then the quick budget, which wins over the variant's."""
    v = resolve_variant(variant) if isinstance(variant, str) else variant
    if v.members:
        members = ", ".join(v.members)
        raise ConfigError(
            f"variant: got {v.name!r}, a portfolio; allowed: one of its member variants "
            f"({members}), each run apart"
        )
    own = v.arm_overrides(arm.brain, arm.environment)
    late = any(o.startswith("training.from_generation") for o in own)
    quick_budget = (*QUICK_OVERRIDES, *(QUICK_STAGE if late else ())) if quick else ()
    return [*arm.overrides, *own, *quick_budget]


def select_arms(names: tuple[str, ...] | None) -> tuple[Arm, ...]:
    """The arms named (in the report's order), or all; an unknown name is one clear error."""
    if names is None:
        return ARMS
    known = {a.id: a for a in ARMS}
    for n in names:
        if n not in known:
            raise ConfigError(f"--arms: got {n!r}; allowed: a comma-separated subset of "
                              f"{', '.join(known)}")  # fmt: skip
    if not names:
        raise ConfigError("--arms: got ''; allowed: at least one arm")
    return tuple(a for a in ARMS if a.id in set(names))


def run_dir_of(out_dir: Path, arm: Arm, seed: int) -> Path:
    return out_dir / "runs" / f"{arm.id}-seed{seed}"


def arm_seeds(out_dir: Path) -> dict[str, Any]:
    import json

    return json.loads((out_dir / "reproduce.json").read_text(encoding="utf-8"))


def _jobs(
    out_dir: Path, variant: Variant, chosen: tuple[Arm, ...], seed_list: list[int], quick: bool
) -> list[tuple[Config, Path]]:
    """Every run of the reproduction: (config, run directory), a portfolio's member runs
    under ``searches/``."""
    members = [study_variant(m) for m in variant.members]
    jobs = []
    for arm in chosen:
        for s in seed_list:
            for m in members or [variant]:
                config = load_config(arm.preset, arm_overrides(arm, m, quick), seed=s)
                if members:
                    jobs.append((config, member_dir(out_dir, m.name, arm.id, s)))
                else:
                    jobs.append((config, run_dir_of(out_dir, arm, s)))
    return jobs


def planned_runs(out_dir: Path, arguments: dict[str, Any]) -> list[tuple[Config, Path]]:
    """The runs a reproduction with these recorded arguments makes (``evobrains status``)."""
    arms = arguments.get("arms")
    seeds = arguments.get("seeds") or (QUICK_SEEDS if arguments.get("quick") else DEFAULT_SEEDS)
    base = int(arguments.get("seed_base") or 0)
    variant = resolve_variant(
        arguments.get("variant") or DEFAULT_VARIANT, arguments.get("variant_file")
    )
    chosen = select_arms(tuple(arms) if arms else None)
    seed_list = [base + k for k in range(seeds)]
    return _jobs(Path(out_dir), variant, chosen, seed_list, bool(arguments.get("quick")))


def reproduce(
    out_dir: Path,
    *,
    seeds: int,
    seed_base: int,
    quick: bool,
    backend: str = "local",
    progress: bool = True,
    variant: str = DEFAULT_VARIANT,
    variant_file: dict[str, Any] | None = None,
    arms: tuple[str, ...] | None = None,
    compare: str | None = None,
    address: str = "",
    workers: int = 0,
) -> list[Claim]:
    """Evolve every arm (or the ``arms`` named) for every seed (``backend`` 'ray': side by
    side on the cluster at ``address`` with ``workers`` CPUs), then measure and report
    (:func:`build_report`). ``variant``: a name of the study's variants (``variant_names``);
    ``variant_file``: a user's variant of that name, as :func:`read_variant_file` gives it."""
    v = resolve_variant(variant, variant_file)
    chosen = select_arms(arms)
    t0 = time.perf_counter()
    # the quick budget comes last, so that it wins over a variant's budget
    overrides = (*v.overrides, *(QUICK_OVERRIDES if quick else ()))
    seed_list = [seed_base + k for k in range(seeds)]
    jobs = _jobs(out_dir, v, chosen, seed_list, quick)
    atomic_write_json(
        out_dir / "reproduce.json",
        {
            "paper": "capi-doya-2005",
            "seeds": seed_list,
            "quick": quick,
            "backend": backend,
            "arms": [a.id for a in chosen],
            "variant": v.name,
            "variant_note": v.note,
            "overrides": list(overrides),
            # the arms whose food and water swap get these too (strong-stage's stage)
            "changing_overrides": list(v.environments.get("changing", ())),
            **({"members": list(v.members)} if v.members else {}),
            **({"variant_file": variant_file} if variant_file is not None else {}),
            **_compare_info(compare),
        },
    )
    run_jobs(jobs, backend=backend, progress=progress, address=address, workers=workers)
    evolve_s = time.perf_counter() - t0
    return build_report(out_dir, evolve_s=evolve_s, progress=progress)


def build_report(
    out_dir: Path,
    *,
    evolve_s: float | None = None,
    progress: bool = False,
    compare: str | None = None,
) -> list[Claim]:
    """Re-measure, draw, check the claims and write report.html from the run directories;
    ``compare`` names another reproduction to show beside this one, recorded in
    reproduce.json for the reports after."""
    from . import claims as measure
    from . import explain, figures, levels, tuned

    out_dir = Path(out_dir)
    if compare:
        atomic_write_json(out_dir / "reproduce.json",
                          {**arm_seeds(out_dir), **_compare_info(compare)})  # fmt: skip
    info = arm_seeds(out_dir)
    chosen = []  # each seed whose member searches have all finished
    if info.get("members"):
        chosen = choose(out_dir, info["members"], info["arms"], info["seeds"])
    t0 = time.perf_counter()
    data = measure.collect(
        out_dir,
        select_arms(tuple(info.get("arms", [a.id for a in ARMS]))),
        info["seeds"],
        episodes=QUICK_EVAL_EPISODES if info["quick"] else EVAL_EPISODES,
        confirm_episodes=QUICK_CONFIRM_EPISODES if info["quick"] else levels.CONFIRM_EPISODES,
    )
    data["portfolio"] = chosen
    claims = measure.check_claims(data)
    write_claims(out_dir / "claims.json", claims)
    again = measure.remeasured(data)
    atomic_write_json(out_dir / "remeasured.json", again)
    data["remeasured"] = again
    other = levels.read_remeasured(info.get("compare"))
    data["levels"] = levels.measure_levels(info["seeds"], data["episodes"], again, other)
    data["level_names"] = {
        "certificate": "certificate (built)",
        "search": f"{info.get('variant', 'paper')} search (this run)",
        **({"compare": f"{info.get('compare_variant', 'other')} search (compared)"}
           if other else {}),
        "scripted": "scripted policy",
    }  # fmt: skip
    if archive_search(info):  # the bar is per seed: read each by its layout
        data["ceilings"] = levels.cached_ceilings(
            out_dir, again, data["episodes"], iterations=4 if info["quick"] else 25
        )
        tuned.add_level(out_dir, info, data, progress)
    atomic_write_json(out_dir / "levels.json", data["levels"])
    data["confirmed"] = levels.confirmations(data)
    atomic_write_json(out_dir / "confirmed.json", data["confirmed"])
    why = explain.explain(claims, data)
    atomic_write_json(out_dir / "explanations.json", why)
    figs = figures.draw_all(out_dir, data)
    timing = {
        "evolution_s": evolve_s if evolve_s is not None else info.get("evolution_s"),
        "analysis_s": time.perf_counter() - t0,
    }
    if evolve_s is not None:
        info = {**info, "evolution_s": evolve_s}
        atomic_write_json(out_dir / "reproduce.json", info)
    figures.write_report(out_dir, data, claims, figs, info, timing, why)
    return claims
