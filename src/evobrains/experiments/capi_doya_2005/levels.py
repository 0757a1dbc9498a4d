"""Four levels per brain and environment: what each brain can represent against what each
search finds.

* ``certificate``: the built controller of :mod:`.certificates` (the FFNN's distilled from
  :mod:`.pose_memory`'s memoryless rules),
* ``tuned`` (strong reproductions): the same with every weight tuned per layout
  (:mod:`.tuned`),
* ``search``: this reproduction's evolved bests (its variant: the paper's GA, or strong),
* ``compare``: another reproduction's, when one is named (``reproduce --compare DIR``),
* ``scripted``: the policy that knows the sequence and the landmarks (the ceiling).

Per seed, a strong reproduction also shows each LRNN run's layout ceiling
(:func:`layout_ceilings`): the certificate with its motor gains tuned for that layout on
tuning episodes, so a seed that misses the bar is read against what the layout allows,
and each run's reported genome on :data:`CONFIRM_EPISODES` more episodes
(:func:`confirmations`): 20 test episodes read a controller's fitness to about +-0.3-1.1
(one standard error), so a level reached on them alone can be luck.

All on the same held-out test episodes of each seed's layout, so the levels compare like
with like. The first screen of the report is this table and its figure: a failing claim
reads differently when the brain could have done it.
"""

from __future__ import annotations

import json
from dataclasses import astuple
from pathlib import Path
from typing import Any

import numpy as np

from ...config import load_config
from ...report.html import short
from ...runs.atomic import atomic_write_json
from ...seeding import TUNING, generator, held_out_seeds, tuning_seeds
from ...tasks import build_problem
from ..archive import merged_rows, read_rows
from ..claims import nanmean
from .bars import CONFIRM_EPISODES, LEVELS, _level, confirmations, levels_for
from .certificates import certificates_for, lrnn_certificate, tune_gains
from .pose_memory import DISTIL_EPISODES
from .readings import BRAINS, ENVS, alternation
from .row_cache import digest, reused

__all__ = [
    "measure_levels",
    "levels_table",
    "levels_figure",
    "order_summary",
    "seed_levels",
    "seed_levels_summary",
    "layout_ceilings",
    "cached_ceilings",
    "confirmations",
    "LEVELS",
    "levels_for",
]

ENV_NAMES = {
    "fixed": "Fixed environment",
    "changing": "Changing environment",
    "2tactile": "2 tactile units, no nest reward (changing)",
}


def problem_for(preset: str, *, seed: int, overrides: tuple[str, ...] = ()) -> Any:
    return build_problem(load_config(preset, overrides, seed=seed).problem_spec())


def env_problem(env: str, brain: str, *, seed: int) -> Any:
    """The problem of one environment and brain on seed ``seed``'s layout, as the
    reproduction's arm builds it: the 2-tactile arms are the LRNN's 2-tactile preset with
    the brain set over it."""
    if env == "2tactile":
        return problem_for(
            "foraging-lrnn-changing-2tactile", seed=seed, overrides=(f'brain.name="{brain}"',)
        )
    return problem_for(f"foraging-{brain}-{env}", seed=seed)


def _choice_seeds(seed: int, episodes: int | None = None) -> np.ndarray:
    """``episodes`` (default :data:`TUNING_EPISODES`) tuning episodes after those the FFNN's
    distillation fitted on (layout 0's): a construction is not chosen, nor tuned, on the
    episodes it was fitted to."""
    n = TUNING_EPISODES if episodes is None else episodes
    return tuning_seeds(seed, DISTIL_EPISODES + n)[DISTIL_EPISODES:]


def _best_construction(
    pr: Any, constructions: dict[str, np.ndarray], seeds: np.ndarray
) -> tuple[str, np.ndarray]:
    """The construction with the highest mean fitness on ``seeds`` (the first on a tie)."""
    if len(constructions) == 1:
        return next(iter(constructions.items()))
    names = list(constructions)
    f = _mean_fitness(pr, seeds)(np.stack([constructions[n] for n in names]))
    best = int(np.argmax(f))
    return names[best], constructions[names[best]]


def measure_levels(
    seeds: list[int],
    episodes: int,
    remeasured: list[dict[str, Any]],
    compare: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """{"<env>-<brain>": {level: {"fitness", "nest_alternation"}}} over ``seeds``.

    A brain's certificate on a layout is the best of its constructions
    (:func:`.certificates.certificates_for`) on :data:`TUNING_EPISODES` of that layout's
    *tuning* episodes (:func:`_choice_seeds`), then measured on the test episodes;
    ``certificate["constructions"]`` counts the layouts each construction served."""
    out: dict[str, Any] = {}
    for env in ENVS:
        for brain in BRAINS:
            arm = f"{env}-{brain}"
            row: dict[str, Any] = {}
            cert, scripted, alt, chosen = [], [], [], {}
            for s in seeds:
                pr = env_problem(env, brain, seed=s)
                ts = held_out_seeds(s, episodes)
                scripted.append(float(pr.evaluate_policy("scripted", ts).mean()))
                built = certificates_for(brain, pr.landmarks, pr.world.n_inputs)
                name, g = _best_construction(pr, built, _choice_seeds(s))
                chosen[name] = chosen.get(name, 0) + 1
                f, c = pr.evaluate_visits(np.repeat(g[None], episodes, axis=0), ts[:, None])
                cert.append(float(f.mean()))
                alt.append(alternation(c))
            if cert:
                row["certificate"] = {
                    "fitness": float(np.mean(cert)),
                    "nest_alternation": nanmean(alt),
                    "constructions": chosen,
                }
            for level, rows in (("search", remeasured), ("compare", compare or [])):
                mine = [r for r in rows if r["arm"] == arm]
                if mine:
                    row[level] = {
                        "fitness": float(np.mean([r["fitness"] for r in mine])),
                        "nest_alternation": nanmean([r["nest_alternation"] for r in mine]),
                        "seeds": len(mine),
                    }
            row["scripted"] = {"fitness": float(np.mean(scripted))}
            out[arm] = row
    return out


def read_remeasured(out_dir: str | Path | None) -> list[dict[str, Any]] | None:
    if not out_dir:
        return None
    path = Path(out_dir) / "remeasured.json"
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None


def levels_table(levels: dict[str, Any], names: dict[str, str]) -> list[dict[str, Any]]:
    """One row per environment and brain: fitness (nest alternation) at each level; a level
    measured on fewer seeds than the most any arm has there says how many."""
    most = {
        lv: max([r[lv].get("seeds", 0) for r in levels.values() if lv in r] or [0]) for lv in names
    }
    rows = []
    for arm, row in levels.items():
        out = {"arm": arm}
        for level, label in names.items():
            v = row.get(level)
            if v is None:
                out[label] = "-"
            elif v.get("nest_alternation") is not None:
                out[label] = f"{v['fitness']:.1f} ({v['nest_alternation']:.2f})"
            else:
                out[label] = f"{v['fitness']:.1f}"
            if v is not None and v.get("seeds", most[level]) < most[level]:
                out[label] += f" [{v['seeds']} of {most[level]} seeds]"
        # which construction served how many layouts (chosen on tuning episodes)
        built = row.get("certificate", {}).get("constructions") or {}
        out["certificate built as"] = ", ".join(f"{k} ({n})" for k, n in built.items()) or "-"
        rows.append(out)
    return rows


def levels_figure(levels: dict[str, Any], names: dict[str, str]) -> tuple[Any, str]:
    import matplotlib.pyplot as plt

    arms = list(levels)
    fig, ax = plt.subplots(figsize=(max(10.0, 1.35 * len(arms)), 3.6))
    width = 0.8 / len(names)
    for k, (level, label) in enumerate(names.items()):
        vals = [levels[a].get(level, {}).get("fitness", np.nan) for a in arms]
        ax.bar(np.arange(len(arms)) + (k - (len(names) - 1) / 2) * width, vals, width, label=label)
    ax.set_xticks(np.arange(len(arms)), arms, fontsize=9)
    ax.set_ylabel("fitness on held-out episodes")
    ax.axhline(0, color="k", lw=0.5)
    # above the axes: inside, the scripted ceiling's bars (about 24) ran under it
    ax.legend(
        fontsize=8, ncol=len(names), loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False
    )
    fig.tight_layout()
    caption = (
        "What each brain can represent (certificate: a built controller in the paper's "
        "genome layout, the FFNN's distilled from memoryless rules that let its pose hold the "
        "bit, so a lower bound, which a search may pass; with 2 tactile units the same rules "
        "without the nest's touch) against what each search "
        "finds, and the scripted ceiling; mean fitness over the seeds' layouts on the same "
        "held-out test episodes."
    )
    if "tuned" in names:
        caption += (
            f" {names['tuned'].capitalize()}: the best construction of each layout with every "
            "weight moved by CMA-ES on tuning episodes (never the test episodes); a lower "
            "bound still."
        )
    return fig, caption


def order_summary(levels: dict[str, Any], names: dict[str, str]) -> str:
    """Whether LRNN > GRNN > FFNN holds at each level, per environment, in one line each
    (a level missing a brain says so: a missing certificate is not a 0)."""
    lines = []
    for env in (e for e in ENVS if all(f"{e}-{b}" in levels for b in BRAINS)):
        parts = []
        for level, label in names.items():
            if level == "scripted":  # the same policy for every brain: no order to test
                continue
            f = {b: levels[f"{env}-{b}"].get(level, {}).get("fitness") for b in BRAINS}
            if all(v is None for v in f.values()):
                parts.append(f"{label}: not measured in this environment")
                continue
            if any(v is None for v in f.values()):
                have = ", ".join(f"{b} {v:.1f}" for b, v in f.items() if v is not None)
                parts.append(f"{label}: not all three brains measured ({have})")
                continue
            n = {b: levels[f"{env}-{b}"][level].get("seeds") for b in BRAINS}
            if len(set(n.values())) > 1:  # a reproduction in progress: unlike sets of layouts
                seeds = ", ".join(f"{b} {n[b]}" for b in BRAINS)
                parts.append(
                    f"{label}: not compared until every brain has as many seeds (seeds: {seeds})"
                )
                continue
            holds = f["lrnn"] > f["grnn"] > f["ffnn"]
            vals = ", ".join(f"{b} {f[b]:.1f}" for b in BRAINS)
            parts.append(
                f"{label}: LRNN > GRNN > FFNN {'holds' if holds else 'does not hold'} "
                f"in the means ({vals})"
            )
        lines.append(f"{ENV_NAMES[env]}. " + "; ".join(parts) + ".")
    if lines:  # a difference of means over ten layouts can be noise: the claims test it
        lines.append(
            "Means over the seeds' layouts; whether a search's order is more than "
            "noise is the changing-order claim's test (below)."
        )
    return "\n\n".join(lines)


TUNING_EPISODES = 20
CEILING = "ceiling (tuned certificate)"
SWAP = "first visit after a swap right"  # swap_first_visit of remeasured.json
STATE_GOAL = "next target from hidden / memory / baseline"  # remeasured.json's *_goal_*
STATE_GOAL_NOTE = (
    f"{STATE_GOAL.capitalize()}: how often the sequence's next target is read right from the "
    "on/off pattern of the hidden units (and of the LRNN's memory units), fitted on half the "
    "episodes and scored on the other half, against always naming the commonest target. "
    "An FFNN's hidden units see only the present inputs, so what they tell is what the robot "
    "senses now (the landmark it touches, the one it steers to): above the baseline is not "
    "memory there, and in a brain with memory units the memory column is the one to read."
)
CONFIRMED = "on {n} more episodes: fitness / alternation / level"


def _mean_fitness(pr: Any, seeds: np.ndarray) -> Any:
    """genomes (N, G) -> their mean fitness (N,) on the same episodes ``seeds``."""

    def score(genomes: np.ndarray) -> np.ndarray:
        n, k = genomes.shape[0], seeds.size
        f = pr.evaluate(np.repeat(genomes, k, axis=0), np.tile(seeds, n)[:, None])
        return f.reshape(n, k).mean(axis=1)

    return score


def layout_ceilings(
    remeasured: list[dict[str, Any]],
    episodes: int,
    *,
    iterations: int = 25,
    cached: list[dict[str, Any]] | None = None,
) -> list[dict[str, Any]]:
    """For each LRNN run of ``remeasured`` (every environment of :data:`ENVS`): the
    certificate with its motor gains tuned for the run's layout (:func:`~.certificates.
    tune_gains`, on :data:`TUNING_EPISODES` tuning episodes of the run seed), scored on the
    run's ``episodes`` test episodes. The bar asks fitness >= 15 of every seed; this says
    how far above it each layout's hand-built controller gets. Deterministic per seed;
    ``iterations`` of the tuning (about 240 tuning episodes each). ``cached``: rows of an
    earlier build, reused when their key (these settings, the untuned certificate) matches."""
    out = []
    for r in sorted(remeasured, key=lambda r: (r["arm"], r["seed"])):
        env, _, brain = r["arm"].partition("-")
        if brain != "lrnn" or env not in ENVS:
            continue
        s = int(r["seed"])
        pr = env_problem(env, "lrnn", seed=s)
        n_in = pr.world.n_inputs
        key = {
            "iterations": iterations,
            "tuning_episodes": TUNING_EPISODES,
            "episodes": episodes,
            "start_digest": digest(lrnn_certificate(n_in)),
        }
        prev = reused(cached, r["arm"], s, key)
        if prev is not None:
            out.append(prev)
            continue
        score = _mean_fitness(pr, tuning_seeds(s, TUNING_EPISODES))
        gains, tuned = tune_gains(score, generator(s, TUNING), iterations=iterations, n_inputs=n_in)
        test = held_out_seeds(s, episodes)
        g = np.repeat(lrnn_certificate(n_in, gains)[None], episodes, axis=0)
        f, c = pr.evaluate_visits(g, test[:, None])
        out.append(
            {
                "arm": r["arm"],
                "seed": s,
                "fitness": float(f.mean()),
                "nest_alternation": alternation(c),
                "tuning_fitness": tuned,
                "gains": list(astuple(gains)),  # MotorGains' field order
                **key,
            }
        )
    return out


def cached_ceilings(
    out_dir: str | Path, runs: list[dict[str, Any]], episodes: int, *, iterations: int = 25
) -> list[dict[str, Any]]:
    """:func:`layout_ceilings` of ``runs`` through ``out_dir/ceilings.json``: its rows reused
    where their key matches, the file rewritten with these rows and its rows of other runs."""
    path = Path(out_dir) / "ceilings.json"
    old = read_rows(path, "layout ceilings")
    rows = layout_ceilings(runs, episodes, iterations=iterations, cached=old)
    atomic_write_json(path, merged_rows(rows, old))
    return rows


def seed_levels(
    remeasured: list[dict[str, Any]],
    ceilings: list[dict[str, Any]] | None = None,
    confirmed: list[dict[str, Any]] | None = None,
    tuned: list[dict[str, Any]] | None = None,
) -> list[dict[str, Any]]:
    """One row per run of ``remeasured.json``: its best's test fitness and nest alternation,
    the level they reach (:data:`LEVELS`) and the episodes its search spent; with ``tuned``
    (:func:`.tuned.tuned_certificates`, every brain) or else ``ceilings``
    (:func:`layout_ceilings`, the LRNN), the tuned certificate's test fitness on the run's
    layout beside it; with ``confirmed`` (:func:`confirmations`), the same genome on more
    episodes."""
    if tuned is not None:
        ceilings = tuned
    top = {(c["arm"], c["seed"]): c for c in ceilings or []}
    again = {(c["arm"], c["seed"]): c for c in confirmed or []}
    rows = []
    for r in sorted(remeasured, key=lambda r: (r["arm"], r["seed"])):
        alt = r.get("nest_alternation")
        alt = None if alt is None or not np.isfinite(alt) else float(alt)
        row = {
            "arm": r["arm"],
            "seed": r["seed"],
            "fitness": round(float(r["fitness"]), 2),
            "nest alternation": "-" if alt is None else round(alt, 2),
            "level": _level(float(r["fitness"]), alt, r["arm"]),
            "episodes": int(r["episodes"]),
        }
        if "search" in r:  # a portfolio's: the member search whose genome is reported
            row["search"] = r["search"]
        swap = r.get("swap_first_visit")  # what the near misses get wrong
        row[SWAP] = "-" if swap is None or not np.isfinite(swap) else round(float(swap), 2)
        if "hidden_goal_accuracy" in r:  # where the brain keeps the phase, if anywhere
            mem = r.get("memory_goal_accuracy")
            row[STATE_GOAL] = (
                f"{r['hidden_goal_accuracy']:.2f} / "
                f"{'-' if mem is None else format(mem, '.2f')} / "
                f"{r['goal_baseline']:.2f}"
            )
        if ceilings is not None:
            c = top.get((r["arm"], r["seed"]))
            row[CEILING] = "-" if c is None else round(c["fitness"], 2)
        if confirmed is not None:
            c = again.get((r["arm"], r["seed"]))
            key = CONFIRMED.format(n=c["episodes"] if c else CONFIRM_EPISODES)
            a = np.nan if c is None else c["nest_alternation"]
            alt = "-" if np.isnan(a) else f"{a:.2f}"
            row[key] = "-" if c is None else f"{c['fitness']:.2f} / {alt} / {c['level']}"
        rows.append(row)
    return rows


def seed_levels_summary(rows: list[dict[str, Any]], *, tuned: bool = False) -> str:
    """Per arm: how many seeds reach each level, in one line each; ``tuned``: the ceiling
    column holds :mod:`.tuned`'s certificates (else the LRNN's gain-tuned ones)."""
    how = (
        "the best construction with every weight tuned for the layout"
        if tuned
        else "the certificate's motor gains tuned per layout"
    )
    lines = []
    for arm in dict.fromkeys(r["arm"] for r in rows):
        mine = [r for r in rows if r["arm"] == arm]
        bar = sum(r["level"] == "bar" for r in mine)
        mid = sum(r["level"] in ("bar", "intermediate") for r in mine)
        (_, bar_f, bar_a), (_, mid_f, mid_a) = levels_for(arm)
        lines.append(
            f"{arm}: {bar} of {len(mine)} seeds at the bar (fitness >= {bar_f:g} with nest "
            f"alternation >= {bar_a:g}), {mid} at least at the intermediate level (>= "
            f"{mid_f:g} with >= {mid_a:g}); median "
            f"{int(np.median([r['episodes'] for r in mine])):,} episodes searched per seed."
        )
        again = [r[k] for r in mine for k in r if k.startswith("on ") and r[k] != "-"]
        if again:
            n = next(k for k in mine[0] if k.startswith("on ")).split()[1]
            lv = [a.rsplit(" / ", 1)[1] for a in again]
            lines[-1] += (
                f" On {n} more episodes (never the test episodes, nor those the genome was "
                f"chosen on): {lv.count('bar')} at the bar, "
                f"{lv.count('bar') + lv.count('intermediate')} at least intermediate."
            )
        tops = [r[CEILING] for r in mine if isinstance(r.get(CEILING), float)]
        if tops:
            lines[-1] += (
                f" Layout ceilings ({how}): "
                f"{min(tops):.2f}-{max(tops):.2f}, {sum(t >= bar_f for t in tops)} of "
                f"{len(tops)} at or above the bar's fitness."
            )
    return "\n\n".join(lines)


def claims_side_by_side(
    claims: list, compare: str | None, variant: str, compare_variant: str
) -> list[dict[str, str]]:
    """One row per claim of this reproduction or the compared one: each one's verdict and
    deciding numbers, "not measured" where its arms were not run (the compared directory's
    claims.json; [] without one)."""
    if not compare or not (Path(compare) / "claims.json").is_file():
        return []
    other = json.loads((Path(compare) / "claims.json").read_text(encoding="utf-8"))
    here = {c.id: {"passed": c.passed, "deciding": c.deciding or {}} for c in claims}
    there = {c["id"]: c for c in other}

    def cell(c: dict | None) -> str:
        if c is None:
            return "not measured"
        nums = ", ".join(f"{k} {short(v, 3)}" for k, v in (c.get("deciding") or {}).items())
        return ("holds" if c["passed"] else "does not hold") + (f" ({nums})" if nums else "")

    ids = [*there, *(i for i in here if i not in there)]
    return [
        {
            "claim": i,
            f"{variant} (this run)": cell(here.get(i)),
            f"{compare_variant} (compared)": cell(there.get(i)),
        }
        for i in ids
    ]
