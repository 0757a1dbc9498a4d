"""For every failing Capi & Doya claim: what was measured and what may explain it.

The issue asks that where a claim fails the report says what was measured and what may
explain it. Each paragraph is computed from the claim's numbers and from three diagnostics
of the re-measured best controllers (:func:`.claims.collect`):

- luck kept by lazy evaluation: the best fitness stored by evolution (one episode, never
  re-sampled) against the same controller's mean over fresh episodes, and the
  episode-to-episode spread of that controller's score;
- the nest alternation: how often the destination after the nest changes, 1.0 for the
  sequence, 0.0 for a memoryless loop through the three landmarks;
- the scripted policy (knows the layout and the sequence: an upper bound) and doing nothing.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .archive_claims import archive_search
from .claims import BRAINS, MEMORY_ACCURACY_MIN
from .levels import ENVS, LEVELS

__all__ = ["explain", "arm_diagnostics"]

LABEL = {"ffnn": "FFNN", "grnn": "GRNN", "lrnn": "LRNN"}


def _mean(values: list[float]) -> float:
    v = np.asarray(values, dtype=np.float64)
    v = v[~np.isnan(v)]
    return float(v.mean()) if v.size else float("nan")


def arm_diagnostics(runs: list[dict[str, Any]]) -> dict[str, float]:
    """Means over an arm's seeds of the numbers the paragraphs quote."""
    if not runs:
        return {}
    st = [r["stats"] for r in runs]
    return {
        "stored_best": _mean([r["best"]["fitness"] for r in runs]),
        "remeasured": _mean([s["fitness"] for s in st]),
        "episode_sd": _mean([s["fitness_sd"] for s in st]),
        "correct": _mean([s["correct_visits"] for s in st]),
        "wrong": _mean([s["wrong_visits"] for s in st]),
        "in_order": _mean([s["in_order_fraction"] for s in st]),
        "alternation": _mean([s["nest_alternation"] for s in st]),
        "scripted": _mean([r["policies"]["scripted"] for r in runs]),
        "idle": _mean([r["policies"]["idle"] for r in runs]),
    }


def _f(x: float, nd: int = 1) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{nd}f}"


def _pct(x: float) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{100 * x:.0f} %"


def _behaviour(d: dict[str, dict[str, float]], env: str) -> str:
    parts = ", ".join(
        f"{LABEL[b]} {_f(d[b]['correct'])} in order and {_f(d[b]['wrong'])} wrong "
        f"({_pct(d[b]['in_order'])} in order, nest alternation {_pct(d[b]['alternation'])})"
        for b in BRAINS
        if d.get(b)
    )
    return (
        f"Per {env} episode the best controllers make {parts}. The sequence needs 100 % in "
        "order and a nest alternation of 100 % (leave the nest for water after food and for "
        "food after water); a loop through the three landmarks, which needs no memory, makes "
        "2 of every 3 visits in order and has an alternation of 0 %."
    )


def _luck(d: dict[str, dict[str, float]], env: str, chosen: bool = False) -> str:
    """``chosen``: the stored best is a genome chosen on selection episodes (the strong
    searches), not a lazily evaluated one."""
    parts = ", ".join(
        f"{LABEL[b]} {_f(d[b]['stored_best'])} stored vs {_f(d[b]['remeasured'])} re-measured"
        for b in BRAINS
        if d.get(b)
    )
    rows = [d[b] for b in BRAINS if d.get(b)]
    sd = _mean([r["episode_sd"] for r in rows])
    spread = max(r["remeasured"] for r in rows) - min(r["remeasured"] for r in rows)
    scripted = _mean([r["scripted"] for r in rows])
    idle = _mean([r["idle"] for r in rows])
    gap = _mean([r["stored_best"] - r["remeasured"] for r in rows])
    compare = (
        f"larger than the {_f(spread)} between the brains' re-measured means"
        if sd > spread
        else f"against {_f(spread)} between the brains' re-measured means"
    )
    how = (
        "The search chose its reported genome on its selection episodes among its best elites, "
        "so that choice keeps some luck: its selection score"
        if chosen
        else "Lazy evaluation scores each controller on one episode and keeps that score: the "
        "best fitness evolution stored"
    )
    return (
        f"{how} against the same controller's mean over fresh "
        f"{env} episodes is {parts} (on average {_f(gap)} of the stored score is luck); one "
        f"controller's score varies by sd {_f(sd)} from episode to episode, {compare}. "
        f"For scale: the scripted policy (knows the layout and the sequence) scores "
        f"{_f(scripted)}, doing nothing {_f(idle)}."
    )


def _verdict(d: dict[str, dict[str, float]]) -> str:
    """One sentence, from the numbers, on whether any brain follows the sequence."""
    rows = {b: d[b] for b in BRAINS if d.get(b)}
    if not rows or any(r["in_order"] >= 0.8 for r in rows.values()):
        return " "
    text = " None of the brains follows the sequence (all below 80 % of visits in order)"
    if "lrnn" in rows and "ffnn" in rows and rows["lrnn"]["in_order"] <= rows["ffnn"]["in_order"]:
        text += ", and the LRNN keeps no more of its visits in order than the memoryless FFNN"
    return text + ": its memory gives it no edge in what evolution found. "


def _archive_convergence(m: dict[str, Any]) -> str:
    med = m["t90_median"]
    flat = [b.upper() for b in BRAINS if not np.isfinite(med[b])]
    why = [text for bad, text in (
        (bool(flat), f"no {' or '.join(flat)} run's archive best rose above its start"),
        (med["ffnn"] > 0.2, "FFNN's median t90 is later than 20 % of the run"),
        (med["lrnn"] <= med["ffnn"], "LRNN's archive best does not rise later than FFNN's"),
        (not m["lrnn_ends_best"], "LRNN does not end highest (see changing-order)"),
        (m["share_of_rise_after_80pct_of_run"] >= 0.15,
         "the archive's best still rises in the last 20 % of the run"),
    ) if bad]  # fmt: skip
    return (
        "Measured under the archive search: median share of the run by which the archive's "
        f"best covered 90 % of its rise: FFNN {_pct(med['ffnn'])}, GRNN {_pct(med['grnn'])}, "
        f"LRNN {_pct(med['lrnn'])}; share of the rise in the last 20 % of the run "
        f"{_pct(m['share_of_rise_after_80pct_of_run'])}. It fails because "
        + ("; ".join(why) or "of the conditions above")
        + ". A search that keeps finding better elites late is what its long budget is for; "
        "the paper's GA converged in 100 generations."
    )


def _two_tactile_certificate(levels: dict[str, Any]) -> str:
    c = levels.get("2tactile-lrnn", {}).get("certificate")
    if c is None:
        return ""
    return (
        f'; an LRNN can use it: its certificate, one memory unit for "nest seen", '
        f"scores {_f(c['fitness'])} with nest alternation {_f(c['nest_alternation'], 2)} "
        "on the same test episodes"
    )


def _where_the_phase_is(remeasured: list[dict[str, Any]]) -> str:
    """The end of the memory claim's paragraph: a controller that does not pursue the
    sequence has no reason to hold its target; of those that do (nest alternation >= 0.9),
    which name it in their memory units' on/off pattern and which do not."""
    rows = [r for r in remeasured if r["arm"] == "changing-lrnn"
            and r.get("memory_goal_accuracy") is not None]  # fmt: skip
    alternates = LEVELS[0][2]  # the bar's nest alternation: the sequence followed
    follow = [r for r in rows if r["nest_alternation"] >= alternates]
    if len(follow) * 2 <= len(rows):
        return (": a controller that does not pursue the sequence's target has no reason to "
                "hold it in memory.")  # fmt: skip
    held = [r for r in follow if r["memory_goal_accuracy"] >= MEMORY_ACCURACY_MIN]
    other = ", ".join(f"seed {r['seed']} {_pct(r['memory_goal_accuracy'])} (hidden units "
                      f"{_pct(r['hidden_goal_accuracy'])})"
                      for r in follow
                      if r["memory_goal_accuracy"] < MEMORY_ACCURACY_MIN)  # fmt: skip
    return (
        f". Of the {len(follow)} seeds whose LRNN alternates at the nest >= "
        f"{_pct(alternates)} of the time, {len(held)} name the next target in their memory "
        f"units' on/off pattern (accuracy >= {_pct(MEMORY_ACCURACY_MIN)})"
        + (f"; the others follow the sequence while their memory pattern names it less well "
           f"({other}). Binary memory units are an LRNN's only state, so what their pattern "
           "does not name the robot keeps in its pose and what it sees, as the FFNN's "
           "construction does (the hidden units read the memory with the present inputs). "
           "The claim reads how evolution stored the phase, not whether it is held."
           if other else ".")
    )  # fmt: skip


def explain(claims: list, data: dict[str, Any]) -> dict[str, str]:
    """Claim id -> one paragraph, for the claims that fail."""
    R = data["runs"]
    diag = {env: {b: arm_diagnostics(R.get(f"{env}-{b}", [])) for b in BRAINS} for env in ENVS}
    chosen = {env: archive_search(R, tuple(f"{env}-{b}" for b in BRAINS))
              for env in ENVS}  # fmt: skip
    out: dict[str, str] = {}
    for c in claims:
        if c.passed:
            continue
        m = c.measured
        if c.id == "changing-order":
            archive = "remeasured_fitness" in m  # a quality-diversity search's reading
            fin = {b: _mean(m["remeasured_fitness" if archive else "final_mean_fitness"][b])
                   for b in BRAINS}  # fmt: skip
            what = ("the reported genomes' fitness on the test episodes" if archive
                    else "final population-mean fitness")  # fmt: skip
            text = (
                f"Measured: {what} FFNN {_f(fin['ffnn'])}, GRNN "
                f"{_f(fin['grnn'])}, LRNN {_f(fin['lrnn'])} (mean over seeds; one-sided p "
                f"LRNN > GRNN {_f(m['lrnn_gt_grnn']['p_greater'], 2)}, GRNN > FFNN "
                f"{_f(m['grnn_gt_ffnn']['p_greater'], 2)}). "
                + _behaviour(diag["changing"], "changing-environment")
                + _verdict(diag["changing"])
                + _luck(diag["changing"], "changing-environment", chosen["changing"])
            )
        elif c.id == "convergence" and "t90_share_of_run" in m:  # an archive search
            text = _archive_convergence(m)
        elif c.id == "convergence":
            med = m["t90_median"]
            why = []
            if med["ffnn"] > 20:
                why.append("FFNN's median t90 is above 20 generations")
            if med["lrnn"] <= med["ffnn"]:
                why.append("LRNN does not rise later than FFNN")
            if not m["lrnn_ends_best"]:
                why.append("LRNN does not end highest (see changing-order)")
            if m["share_of_rise_after_80pct_of_run"] >= 0.15:
                why.append("the population mean still rises in the last 20 % of the run")
            text = (
                f"Measured: median generation by which the population mean covered 90 % of "
                f"its rise: FFNN {_f(med['ffnn'], 0)}, GRNN {_f(med['grnn'], 0)}, LRNN "
                f"{_f(med['lrnn'], 0)}; share of the rise in the last 20 % of the run "
                f"{_pct(m['share_of_rise_after_80pct_of_run'])}. It fails because "
                + ("; ".join(why) or "of the conditions above")
                + ". The rise times may follow genome length (46, 76 and 147 genes searched "
                "with about 20 new evaluations per generation); LRNN's final rank is the "
                "changing-order claim."
            )
        elif c.id == "fixed-environment":
            text = (
                "Measured on fresh episodes of each seed's fixed layout: "
                + ", ".join(
                    f"{LABEL[b]} fitness {_f(m[b]['fitness'])}, "
                    f"{_pct(m[b]['in_order_fraction'])} in order "
                    f"({m[b]['seeds_in_order_ge_0.8']} seeds >= 80 %)"
                    for b in BRAINS
                )
                + ". "
                + (
                    "FFNN's part holds (fitness > 0, >= 4 in-order visits); "
                    if m["ffnn"]["fitness"] > 0 and m["ffnn"]["correct_visits"] >= 4
                    else "FFNN's part fails too; "
                )
                + "GRNN and LRNN would need >= 80 % of >= 4 in-order visits. "
                + _behaviour(diag["fixed"], "fixed-environment")
                + " In a fixed layout a loop already earns a positive score, and under lazy "
                "evaluation a lucky loop is hard to beat. The sequence itself needs no memory "
                "unit here: a memoryless FFNN follows it by the side it holds the nest on (its "
                "certificate), so what this claim measures is the search. "
                + _luck(diag["fixed"], "fixed-environment", chosen["fixed"])
            )
        elif c.id == "memory-encodes-goal":
            lr = diag["changing"]["lrnn"]
            text = (
                f"Measured: the memory pattern predicts the next target with median accuracy "
                f"{_pct(m['median_accuracy'])} against {_pct(m['median_baseline'])} for "
                f"always guessing the commonest target. The evolved LRNNs make "
                f"{_pct(lr.get('in_order', np.nan))} of their visits in order (nest "
                f"alternation {_pct(lr.get('alternation', np.nan))})"
                + _where_the_phase_is(data.get("remeasured") or [])
            )
        elif c.id == "two-tactile":
            cyc, io = m["median_cycles_per_episode"], m["in_order_fraction"]
            fit = {b: _mean(m["remeasured_fitness"][b]) for b in BRAINS}
            text = (
                "Measured: median completed F-N-W-N cycles per episode "
                + ", ".join(f"{LABEL[b]} {_f(cyc[b])}" for b in BRAINS)
                + "; in order "
                + ", ".join(f"{LABEL[b]} {_pct(io[b])}" for b in BRAINS)
                + "; re-measured fitness (food and water visits only) "
                + ", ".join(f"{LABEL[b]} {_f(fit[b])}" for b in BRAINS)
                + ". Without the nest reward and the nest's tactile unit only the nest's "
                "sight tells the agent it has been there (it leaves the view as the robot "
                "crosses it)"
                + _two_tactile_certificate(data.get("levels", {}))
                + ", and "
                + (
                    "the LRNN does no better than the memoryless FFNN. "
                    if m["lrnn_gt_ffnn"]["p_greater"] >= 0.05
                    else "the LRNN beats the FFNN but does not follow the sequence. "
                )
                + _luck(diag["2tactile"], "2-tactile", chosen["2tactile"])
            )
        elif c.id == "hardware-90ms":
            lr = m["lrnn"]
            kept = lr["correct_visits_90ms"] / max(lr["correct_visits_50ms"], 1e-9)
            text = (
                f"Measured: at 90 ms the LRNNs make {_f(lr['correct_visits_90ms'])} in-order "
                f"visits per episode ({_pct(lr['in_order_90ms'])} in order) against "
                f"{_f(lr['correct_visits_50ms'])} ({_pct(lr['in_order_50ms'])}) at 50 ms: "
                f"they keep {_pct(kept)} of their in-order visits"
                + (", so the slower control period itself costs little. " if kept >= 0.8 else ". ")
                + (
                    "The claim fails because the controllers do not follow the sequence at "
                    "50 ms either (see changing-order)."
                    if lr["in_order_50ms"] < 0.7
                    else "The claim fails on the 90 ms numbers themselves."
                )
            )
        else:
            continue
        out[c.id] = text
    return out
