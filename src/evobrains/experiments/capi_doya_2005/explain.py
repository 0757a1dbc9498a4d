"""For every failing Capi & Doya claim: what was measured and what may explain it.

Where a claim fails the report says what was measured, which of its registry's conditions
failed, and what may explain it. Each paragraph is computed from the claim's named
measurements and condition outcomes (``claims.json``) and from three diagnostics of the
re-measured best controllers (:func:`.claims.collect`):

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

from .claims import BRAINS, REGISTRY
from .levels import ENVS, LEVELS
from .qd_readings import archive_search

#: memory-encodes-goal's accuracy threshold, as its registry states it
MEMORY_ACCURACY_MIN = REGISTRY.claim("memory-encodes-goal").conditions[0].spec["threshold"]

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


def _by_brain(m: dict[str, Any], name: str, reduce: Any = _mean) -> dict[str, float]:
    """``name`` with ``{b}`` for each brain: each brain's value (arrays reduced)."""
    out = {}
    for b in BRAINS:
        v = m.get(name.format(b=b))
        out[b] = float("nan") if v is None else float(reduce(np.atleast_1d(v)))
    return out


def _failed(c: Any) -> str:
    """The conditions that failed, as the registry states them, with what was measured."""
    bad = [o for o in c.measured.get("conditions", []) if not o["passed"]]
    if not bad:
        return "of the conditions above"
    return "; ".join(f"{o['rule']} is not met ({_decisive_words(o)})" for o in bad)


def _decisive_words(o: dict[str, Any]) -> str:
    if "p" in o:
        return f"p = {_f(o['p'], 3)}"
    if "count" in o:
        return f"{o['count']} of {o['units']}"
    if "threshold" in o:
        return f"measured {_f(o['value'], 2)}"
    return f"{_f(o['a'], 2)} against {_f(o['b'], 2)}"


def _convergence(c: Any) -> str:
    m = c.measured
    med = _by_brain(m, "changing.t90_share_median.{b}")
    archive = m.get("reading") == "archive"
    curve = "archive's best" if archive else "population mean"
    flat = [b.upper() for b in BRAINS if archive and not np.isfinite(med[b])]
    why = _failed(c) + (
        f"; no {' or '.join(flat)} run's archive best rose above its start" if flat else ""
    )
    tail = (
        " A search that keeps finding better elites late is what its long budget is for; "
        "the paper's GA converged in 100 generations."
        if archive
        else " The rise times may follow genome length (46, 76 and 147 genes searched with "
        "about 20 new evaluations per generation); LRNN's final rank is the changing-order "
        "claim."
    )
    return (
        f"Measured{' under the archive search' if archive else ''}: median share of the run "
        f"by which the {curve} covered 90 % of its rise: FFNN {_pct(med['ffnn'])}, GRNN "
        f"{_pct(med['grnn'])}, LRNN {_pct(med['lrnn'])}; share of the rise in the last 20 % "
        f"of the run {_pct(m['changing.late_rise_share_median'])}. It fails because {why}." + tail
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
    rows = [
        r
        for r in remeasured
        if r["arm"] == "changing-lrnn" and r.get("memory_goal_accuracy") is not None
    ]
    alternates = LEVELS[0][2]  # the bar's nest alternation: the sequence followed
    follow = [r for r in rows if r["nest_alternation"] >= alternates]
    if len(follow) * 2 <= len(rows):
        return (
            ": a controller that does not pursue the sequence's target has no reason to "
            "hold it in memory."
        )
    held = [r for r in follow if r["memory_goal_accuracy"] >= MEMORY_ACCURACY_MIN]
    other = ", ".join(
        f"seed {r['seed']} {_pct(r['memory_goal_accuracy'])} (hidden units "
        f"{_pct(r['hidden_goal_accuracy'])})"
        for r in follow
        if r["memory_goal_accuracy"] < MEMORY_ACCURACY_MIN
    )
    return (
        f". Of the {len(follow)} seeds whose LRNN alternates at the nest >= "
        f"{_pct(alternates)} of the time, {len(held)} name the next target in their memory "
        f"units' on/off pattern (accuracy >= {_pct(MEMORY_ACCURACY_MIN)})"
        + (
            f"; the others follow the sequence while their memory pattern names it less well "
            f"({other}). Binary memory units are an LRNN's only state, so what their pattern "
            "does not name the robot keeps in its pose and what it sees, as the FFNN's "
            "construction does (the hidden units read the memory with the present inputs). "
            "The claim reads how evolution stored the phase, not whether it is held."
            if other
            else "."
        )
    )


def _order(c: Any, diag: dict, chosen: dict) -> str:
    m = c.measured
    fin = _by_brain(m, "changing.order_fitness.{b}")
    p = [o["p"] for o in m["conditions"]]
    what = (
        "the reported genomes' fitness on their confirmation episodes"
        if m.get("reading") == "archive"
        else "final population-mean fitness"
    )
    return (
        f"Measured: {what} FFNN {_f(fin['ffnn'])}, GRNN {_f(fin['grnn'])}, LRNN "
        f"{_f(fin['lrnn'])} (mean over seeds; one-sided p LRNN > GRNN {_f(p[0], 2)}, GRNN > "
        f"FFNN {_f(p[1], 2)}). "
        + _behaviour(diag["changing"], "changing-environment")
        + _verdict(diag["changing"])
        + _luck(diag["changing"], "changing-environment", chosen["changing"])
    )


def _fixed(c: Any, diag: dict, chosen: dict) -> str:
    m = c.measured
    fit = _by_brain(m, "fixed.test_fitness.{b}")
    io = {b: np.atleast_1d(m.get(f"fixed.in_order_fraction.{b}", [np.nan])) for b in BRAINS}
    return (
        "Measured on fresh episodes of each seed's fixed layout: "
        + ", ".join(
            f"{LABEL[b]} fitness {_f(fit[b])}, {_pct(_mean(io[b]))} in order "
            f"({int(np.sum(io[b] >= 0.8))} seeds >= 80 %)"
            for b in BRAINS
        )
        + f". It fails because {_failed(c)}. "
        + _behaviour(diag["fixed"], "fixed-environment")
        + " In a fixed layout a loop already earns a positive score, and under lazy "
        "evaluation a lucky loop is hard to beat. The sequence itself needs no memory "
        "unit here: a memoryless FFNN follows it by the side it holds the nest on (its "
        "certificate), so what this claim measures is the search. "
        + _luck(diag["fixed"], "fixed-environment", chosen["fixed"])
    )


def _memory(c: Any, diag: dict, data: dict) -> str:
    m = c.measured
    acc = np.atleast_1d(m["changing.memory_accuracy.lrnn"])
    base = acc - np.atleast_1d(m["changing.memory_gain.lrnn"])
    lr = diag["changing"]["lrnn"]
    return (
        f"Measured: the memory pattern predicts the next target with median accuracy "
        f"{_pct(float(np.median(acc)))} against {_pct(float(np.median(base)))} for always "
        f"guessing the commonest target. The evolved LRNNs make "
        f"{_pct(lr.get('in_order', np.nan))} of their visits in order (nest alternation "
        f"{_pct(lr.get('alternation', np.nan))})"
        + _where_the_phase_is(data.get("remeasured") or [])
    )


def _two_tactile(c: Any, diag: dict, chosen: dict, data: dict) -> str:
    m = c.measured
    cyc = _by_brain(m, "2tactile.cycles.{b}", np.median)
    io = _by_brain(m, "2tactile.in_order_fraction.{b}")
    fit = _by_brain(m, "2tactile.reported_fitness.{b}")
    beats_ffnn = m["conditions"][2]["passed"]
    return (
        "Measured: median completed F-N-W-N cycles per episode "
        + ", ".join(f"{LABEL[b]} {_f(cyc[b])}" for b in BRAINS)
        + "; in order "
        + ", ".join(f"{LABEL[b]} {_pct(io[b])}" for b in BRAINS)
        + "; fitness on the confirmation episodes (food and water visits only) "
        + ", ".join(f"{LABEL[b]} {_f(fit[b])}" for b in BRAINS)
        + f". It fails because {_failed(c)}. Without the nest reward and the nest's tactile "
        "unit only the nest's sight tells the agent it has been there (it leaves the view as "
        "the robot crosses it)"
        + _two_tactile_certificate(data.get("levels", {}))
        + ", and "
        + (
            "the LRNN beats the FFNN but does not follow the sequence. "
            if beats_ffnn
            else "the LRNN does no better than the memoryless FFNN. "
        )
        + _luck(diag["2tactile"], "2-tactile", chosen["2tactile"])
    )


def _hardware(c: Any) -> str:
    m = c.measured
    v50, v90 = (
        _mean(m["changing.in_order_visits.lrnn"]),
        _mean(m["changing.in_order_visits_90ms.lrnn"]),
    )
    io50 = _mean(m["changing.in_order_fraction.lrnn"])
    io90 = _mean(m["changing.in_order_fraction_90ms.lrnn"])
    kept = float(m["changing.visits_kept_90ms.lrnn"])
    return (
        f"Measured: at 90 ms the LRNNs make {_f(v90)} in-order visits per episode "
        f"({_pct(io90)} in order) against {_f(v50)} ({_pct(io50)}) at 50 ms: they keep "
        f"{_pct(kept)} of their in-order visits"
        + (", so the slower control period itself costs little. " if kept >= 0.8 else ". ")
        + f"It fails because {_failed(c)}"
        + (
            "; the controllers do not follow the sequence at 50 ms either (see changing-order)."
            if io50 < 0.7
            else "; the 90 ms numbers themselves miss."
        )
    )


def explain(claims: list, data: dict[str, Any]) -> dict[str, str]:
    """Claim id -> one paragraph, for the claims that fail."""
    R = data["runs"]
    diag = {env: {b: arm_diagnostics(R.get(f"{env}-{b}", [])) for b in BRAINS} for env in ENVS}
    chosen = {env: archive_search(R, tuple(f"{env}-{b}" for b in BRAINS)) for env in ENVS}
    paragraphs = {
        "changing-order": lambda c: _order(c, diag, chosen),
        "convergence": _convergence,
        "fixed-environment": lambda c: _fixed(c, diag, chosen),
        "memory-encodes-goal": lambda c: _memory(c, diag, data),
        "two-tactile": lambda c: _two_tactile(c, diag, chosen, data),
        "hardware-90ms": _hardware,
    }
    out: dict[str, str] = {}
    for c in claims:
        if c.passed:
            continue
        # a claim without a paragraph of its own still says which conditions failed
        out[c.id] = (
            paragraphs[c.id](c) if c.id in paragraphs else (f"It fails because {_failed(c)}.")
        )
    return out
