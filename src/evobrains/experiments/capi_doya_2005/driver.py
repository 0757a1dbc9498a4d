"""Reproduce Capi & Doya (2005): every arm, every figure, every claim, measured.

Method, as the paper's sections 3-5 lay it out:

1. Evolve FFNN, GRNN (Elman) and LRNN controllers with GAOT's GA (population 500, 100
   generations, Table 1) in the fixed environment (sec. 4.1) and in the changing one, where
   food and water swap at T/3 and back at 2T/3 (sec. 4.2); N seeds each.
2. Evolve the LRNN, with FFNN and GRNN as its comparison, with 2 tactile units and no reward
   for the nest (sec. 4.2, end).
3. Re-measure every evolved best controller on fresh episodes, and run the ones evolved at
   50 ms at the hardware's 90 ms control period (sec. 5).
4. Draw Figs. 4-10 and an animation; check the six claims of ``shared/notes/fidelity.md``
   with statistics over seeds; write ``claims.json`` and ``report.html``.

``build_report(out_dir)`` redoes steps 3-4 from the run directories alone.

``variant`` picks a named set of overrides applied to every arm (``VARIANTS``): ``"paper"``
(the default) is the paper's configuration, unchanged; ``"robust"`` goes beyond the paper
against the noisy fitness that GAOT's lazy evaluation keeps (docs/capi-doya-2005.md). The
variant is recorded in ``reproduce.json`` and in the report.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...config import Config, load_config
from ...params import ConfigError
from ...runs import run_jobs
from ...runs.atomic import atomic_write_json
from ..claims import Claim, write_claims
from .portfolio import PORTFOLIOS, choose, member_dir

__all__ = [
    "ARMS",
    "ALIASES",
    "DEFAULT_SEEDS",
    "QUICK_SEEDS",
    "VARIANTS",
    "reproduce",
    "build_report",
    "planned_runs",
]

DEFAULT_SEEDS = 10
QUICK_SEEDS = 2
# --quick: a small budget that still exercises every arm, figure and claim
QUICK_OVERRIDES = ("population=60", "generations=12")
QUICK_STAGE = ("training.from_generation=7",)  # a late training world within the quick budget
EVAL_EPISODES = 20
QUICK_EVAL_EPISODES = 4
QUICK_CONFIRM_EPISODES = 8  # --quick: the confirmation episodes (bars.CONFIRM_EPISODES)
STRONG_PRESET = "foraging-lrnn-changing-strong"
# the strong preset's search settings (tests/test_capi_doya.py checks they agree)
STRONG_OVERRIDES = (
    'algorithm="map_elites"',
    "population=500",
    "generations=1000",
    "map_elites.bins=20",
    "map_elites.initial=1000",
    "map_elites.iso_sigma=0.1",
    "map_elites.gene_rate=0.05",
    "map_elites.line_sigma=0.0",
    "map_elites.reevaluate=0.1",
    'behaviour.descriptors=["memory_information", "nest_alternation"]',
    "evaluation.episodes=3",
    "evaluation.select_top=30",
    "evaluation.select_episodes=20",
)
# strong-focus (session 6): the strong search, with half the children bred from the elites
# that alternate, the reported genome gated on alternation, and twice the episodes; more
# seeds at the intermediate level, fewer at the bar (docs/capi-doya-2005.md, "Session 6")
FOCUS_OVERRIDES = (
    "generations=2000",
    "map_elites.focus_share=0.5",
    "map_elites.focus_axis=1",
    "map_elites.focus_min=0.8",
    'evaluation.select_gate="nest_alternation"',
    "evaluation.select_gate_min=0.9",
)
# strong-stage (session 8): strong-focus, then 500 generations more in a world whose training
# episodes swap food and water three times (incremental evolution: the archive re-scored there
# at generation 2001); 3.75 M episodes per run (docs/capi-doya-2005.md, "Session 8"). The
# fixed world has no swaps to add: its arms get the 500 generations in the same world.
STAGE_OVERRIDES = ("generations=2500",)
STAGE_CHANGING_OVERRIDES = ("training.swaps=3", "training.from_generation=2001")
# strong-exchange (session 9): strong-focus whose training episodes have food and water in each
# other's place in half of them, from the first generation (foraging_training.py): a controller
# that picks them by position errs there, one that goes by the colour does not. The fixed world
# keeps its layout: there the position is the paper's legitimate cue.
EXCHANGE_CHANGING_OVERRIDES = ("training.exchange=0.5",)
# strong-pool (session 9): strong-stage keeping the archive from before the change as a
# candidate pool, the reported genome chosen among both on the paper world's selection
# episodes (never the test episodes): the better of strong-focus and strong-stage per seed,
# if the selection chooses right. The fixed arms have no change: they run as strong-stage.
POOL_CHANGING_OVERRIDES = (
    *STAGE_CHANGING_OVERRIDES,
    "map_elites.keep_old_archive=true",
    'evaluation.select_world="test"',
)
# strong-sparse (session 11): strong-focus with connection removal: three in ten of the genes
# a child's mutation touches are set to 0 instead of stepped, so a network can get sparser
# (the certificate's always-on memory units have every input at 0); measured on four hard
# layouts only (docs/capi-doya-2005.md, "Session 11")
SPARSE_OVERRIDES = ("map_elites.zero_rate=0.3",)
# strong-sparse-long (session 12): strong-sparse with twice the generations, 6 M episodes (the
# archives' best were still rising at 3 M; docs/capi-doya-2005.md, "Session 12")
LONG_OVERRIDES = ("generations=4000",)
# per variant, the overrides of the arms whose food and water swap (changing, 2tactile)
CHANGING_OVERRIDES = {
    "strong-stage": STAGE_CHANGING_OVERRIDES,
    "strong-exchange": EXCHANGE_CHANGING_OVERRIDES,
    "strong-pool": POOL_CHANGING_OVERRIDES,
}
# a feed-forward brain has no memory to map (its memory_information is always 0, which would
# leave its archive a single row of cells): it maps its in-order visits instead
_FFNN_MAP = ('behaviour.descriptors=["in_order_visits", "nest_alternation"]',)
STRONG_BRAIN_OVERRIDES = {
    v: {"ffnn": _FFNN_MAP}
    for v in (
        "strong-base",
        "strong-focus",
        "strong-stage",
        "strong-exchange",
        "strong-pool",
        "strong-sparse",
        "strong-sparse-long",
    )
}
# named variants: overrides for every arm; "paper" is the faithful configuration
VARIANTS: dict[str, tuple[str, ...]] = {
    "paper": (),
    "robust": ("gaot.reevaluate=true", "evaluation.episodes=3"),
    # beyond the paper, the best configuration found for evolving the F-N-W-N sequence, though it
    # does not reliably solve it: LRNN 78-80 % of visits in order, 3.2-3.8 cycles, fitness 11.0
    # on fresh episodes, 3 seeds (docs/capi-doya-2005.md, "Beyond the paper").
    # Robust, plus 10x Table 1's operator calls per generation (about 300
    # of the 500 rows are new children each generation instead of about 30; under re-evaluation
    # every row is scored anyway, so the extra children cost nothing) and 1000 generations.
    # Cost: about 540k evaluations x 3 episodes per run, about 10x robust and 600x the paper;
    # 200-290 s per arm and seed on one core of this project's 2-core machine.
    "solve": (
        "gaot.reevaluate=true",
        "evaluation.episodes=3",
        "generations=1000",
        "gaot.arith_xover=20",
        "gaot.heuristic_xover=[20, 3]",
        "gaot.simple_xover=20",
        "gaot.boundary_mutation=40",
        "gaot.multi_nonunif_mutation=[60, 3.0]",
        "gaot.nonunif_mutation=[40, 3.0]",
        "gaot.unif_mutation=40",
    ),
    # beyond the paper: the strong search (preset foraging-lrnn-changing-strong): MAP-Elites
    # over what the memory holds x nest alternation with sparse mutations, elites re-scored,
    # the reported genome chosen on held-out selection episodes; 1.5 M episodes per run
    # (named "strong" until session 14, when that name went to the best search: ALIASES)
    "strong-base": STRONG_OVERRIDES,
    "strong-focus": (*STRONG_OVERRIDES, *FOCUS_OVERRIDES),
    "strong-stage": (*STRONG_OVERRIDES, *FOCUS_OVERRIDES, *STAGE_OVERRIDES),
    "strong-exchange": (*STRONG_OVERRIDES, *FOCUS_OVERRIDES),
    "strong-pool": (*STRONG_OVERRIDES, *FOCUS_OVERRIDES, *STAGE_OVERRIDES),
    "strong-sparse": (*STRONG_OVERRIDES, *FOCUS_OVERRIDES, *SPARSE_OVERRIDES),
    "strong-sparse-long": (*STRONG_OVERRIDES, *FOCUS_OVERRIDES, *SPARSE_OVERRIDES, *LONG_OVERRIDES),
    # two searches per arm and seed, chosen between on selection episodes (portfolio.py):
    # the members' own overrides, none of its own
    "strong-portfolio": (),
    "strong-portfolio-long": (),
}
# MAP-Elites variants (per-brain maps, ceilings, confirmations), the portfolios of them last
STRONG_VARIANTS = (*STRONG_BRAIN_OVERRIDES, *PORTFOLIOS)
# the budgets against the paper variant's: 2,638 evaluations of one episode a run (seed 0)
VARIANT_NOTES = {
    "paper": "the paper's configuration (GAOT lazy evaluation, 1 episode per evaluation)",
    "robust": (
        "beyond the paper: every row and the elite re-evaluated each generation, "
        "on the mean of 3 episodes"
    ),
    "solve": (
        "beyond the paper: robust, plus 10x the operator calls per generation and 1000 "
        "generations (about 10x robust's compute)"
    ),
    "strong-base": (
        "beyond the paper: MAP-Elites over what the memory units hold (FFNN: in-order "
        "visits) x nest alternation, sparse mutations, re-scored elites, the reported genome "
        "chosen on 20 held-out selection episodes; 1.5 M episodes per run (about 570x the "
        "paper)"
    ),
    "strong-focus": (
        "beyond the paper: the strong search with half the children bred from elites that "
        "alternate at the nest (focus), the reported genome gated on alternation >= 0.9 on "
        "the selection episodes, and 3 M episodes per run (about 1,100x the paper)"
    ),
    "strong-stage": (
        "beyond the paper: strong-focus, then 500 generations more whose training episodes "
        "swap food and water three times (the archive re-scored in that world at generation "
        "2001); 3.75 M episodes per run (about 1,400x the paper)"
    ),
    "strong-exchange": (
        "beyond the paper: strong-focus whose training episodes (changing worlds) have food "
        "and water in each other's place in half of them, from the first generation; 3 M "
        "episodes per run (about 1,100x the paper)"
    ),
    "strong-pool": (
        "beyond the paper: strong-stage keeping the archive from before the change as a "
        "candidate pool, the reported genome chosen among both archives on the paper world's "
        "selection episodes; 3.75 M episodes per run (about 1,400x the paper)"
    ),
    "strong-sparse": (
        "beyond the paper: strong-focus whose mutations set three in ten of the genes they "
        "touch to 0 (connection removal); 3 M episodes per run (about 1,100x the paper)"
    ),
    "strong-sparse-long": (
        "beyond the paper: strong-sparse with twice the generations; 6 M episodes per run "
        "(about 2,300x the paper)"
    ),
    "strong-portfolio": (
        "beyond the paper: strong-sparse and strong-pool on every arm and seed, the "
        "reported genome the one of the two with the higher fitness on the seed's selection "
        "episodes (among those that passed the alternation gate); 6.75 M episodes per run "
        "(about 2,600x the paper)"
    ),
    "strong-portfolio-long": (
        "beyond the paper: strong-portfolio with strong-sparse-long in place of strong-sparse; "
        "9.75 M episodes per run (about 3,700x the paper)"
    ),
}
DEFAULT_VARIANT = "paper"
# the strong search of issue 11 by the name it is asked for: the best record on the changing
# LRNN (docs/capi-doya-2005.md, "Session 14"); a reproduction runs and records the variant
# named here, so its directory reads the same whichever name started it
ALIASES = {"strong": "strong-portfolio-long"}


def resolve_variant(variant: str) -> str:
    """The variant ``variant`` names (itself, or the one an alias points to); one clear
    error for a name that is neither."""
    name = ALIASES.get(variant, variant)
    if name not in VARIANTS:
        allowed = ", ".join([*VARIANTS, *(f"{a} (= {v})" for a, v in ALIASES.items())])
        raise ConfigError(f"--variant: got {variant!r}; allowed: {allowed}")
    return name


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


def arm_overrides(arm: Arm, variant: str, quick: bool = False) -> list[str]:
    """The overrides of one arm's runs: the arm's own, the variant's (with the strong
    variant's per-brain descriptors), then the quick budget, which wins over the variant's."""
    if variant in PORTFOLIOS:
        members = ", ".join(PORTFOLIOS[variant])
        raise ConfigError(f"variant: got {variant!r}, a portfolio; allowed: one of its member "
                          f"variants ({members}), each run apart")  # fmt: skip
    per_brain = STRONG_BRAIN_OVERRIDES.get(variant, {}).get(arm.brain, ())
    swapping = CHANGING_OVERRIDES.get(variant, ()) if arm.environment != "fixed" else ()
    late = any(o.startswith("training.from_generation") for o in swapping)
    quick_budget = (*QUICK_OVERRIDES, *(QUICK_STAGE if late else ())) if quick else ()
    return [*arm.overrides, *VARIANTS[variant], *per_brain, *swapping, *quick_budget]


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


def _jobs(out_dir: Path, variant: str, chosen: tuple[Arm, ...], seed_list: list[int],
          quick: bool) -> list[tuple[Config, Path]]:  # fmt: skip
    """Every run of the reproduction: (config, run directory), a portfolio's member runs
    under ``searches/``."""
    members = PORTFOLIOS.get(variant)
    jobs = []
    for arm in chosen:
        for s in seed_list:
            for m in members or (variant,):
                config = load_config(arm.preset, arm_overrides(arm, m, quick), seed=s)
                jobs.append((config, member_dir(out_dir, m, arm.id, s) if members
                             else run_dir_of(out_dir, arm, s)))  # fmt: skip
    return jobs


def planned_runs(out_dir: Path, arguments: dict[str, Any]) -> list[tuple[Config, Path]]:
    """The runs a reproduction with these recorded arguments makes (``evobrains status``)."""
    arms = arguments.get("arms")
    seeds = arguments.get("seeds") or (QUICK_SEEDS if arguments.get("quick") else DEFAULT_SEEDS)
    base = int(arguments.get("seed_base") or 0)
    return _jobs(Path(out_dir), resolve_variant(arguments.get("variant") or DEFAULT_VARIANT),
                 select_arms(tuple(arms) if arms else None), [base + k for k in range(seeds)],
                 bool(arguments.get("quick")))  # fmt: skip


def reproduce(
    out_dir: Path,
    *,
    seeds: int,
    seed_base: int,
    quick: bool,
    backend: str = "local",
    progress: bool = True,
    variant: str = DEFAULT_VARIANT,
    arms: tuple[str, ...] | None = None,
    compare: str | None = None,
    address: str = "",
    workers: int = 0,
) -> list[Claim]:
    """Evolve every arm (or the ``arms`` named) for every seed (``backend`` 'ray': side by
    side on the cluster at ``address`` with ``workers`` CPUs), then measure and report
    (:func:`build_report`)."""
    variant = resolve_variant(variant)
    chosen = select_arms(arms)
    t0 = time.perf_counter()
    # the quick budget comes last, so that it wins over a variant's budget
    overrides = (*VARIANTS[variant], *(QUICK_OVERRIDES if quick else ()))
    seed_list = [seed_base + k for k in range(seeds)]
    members = PORTFOLIOS.get(variant)
    jobs = _jobs(out_dir, variant, chosen, seed_list, quick)
    atomic_write_json(
        out_dir / "reproduce.json",
        {
            "paper": "capi-doya-2005",
            "seeds": seed_list,
            "quick": quick,
            "backend": backend,
            "arms": [a.id for a in chosen],
            "variant": variant,
            "variant_note": VARIANT_NOTES[variant],
            "overrides": list(overrides),
            # the arms whose food and water swap get these too (strong-stage's stage)
            "changing_overrides": list(CHANGING_OVERRIDES.get(variant, ())),
            **({"members": list(members)} if members else {}),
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
        chosen = choose(out_dir, info["variant"], info["arms"], info["seeds"])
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
    if info.get("variant") in STRONG_VARIANTS:  # the bar is per seed: read each by its layout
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
