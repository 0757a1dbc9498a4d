"""For every failing zhang-transport claim: what was measured and what may explain it.

It reads the claim's named measurements (``claims.toml``) and its conditions' outcomes
(``measured["conditions"]``, in the registry's order); it decides nothing."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...worlds.transport import TransportProblem
from ..claims import Claim

__all__ = ["explain"]


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100 * v:.1f} %"


def _r(v: Any) -> Any:
    return [round(float(x), 3) for x in v] if isinstance(v, list) else v


def _mean(m: dict[str, Any], name: str) -> float:
    return float(np.mean(m[name]))


def _cmp(name: str, m: dict[str, Any], key: str, o: dict[str, Any]) -> str:
    """A condition 'generation 0 > evolved' on ``episodes.<key>``: both means and its p."""
    g0, ev = _mean(m, f"episodes.{key}.generation0"), _mean(m, f"episodes.{key}.evolved")
    return f"{name}: generation 0 {g0:.3g}, evolved {ev:.3g} (p = {o['p']:.3g})"


def explain(claim: Claim, problem: TransportProblem) -> str:
    """What was measured for a failing claim, and what may explain it (report text)."""
    m, w = claim.measured, problem.world
    cond = m.get("conditions", [])
    if claim.id == "fitness-rises":
        rise, retest = cond
        return (
            f"Best fitness first/last per seed {_r(m['best.first'])} / {_r(m['best.last'])}, "
            f"average {_r(m['mean.first'])} / {_r(m['mean.last'])}: both rose in "
            f"{rise['count']} of {rise['units']} seeds; re-tested mean F "
            f"{_mean(m, 'retest.fitness.final_population'):.2f} vs "
            f"{_mean(m, 'retest.fitness.generation0'):.2f} for generation 0 "
            f"(p = {retest['p']:.3g})."
        )
    if claim.id == "evolved-team-better":
        names = ("final_distance", "collisions", "out_of_sight")
        parts = [_cmp(k, m, k, o) for k, o in zip(names, cond)]
        rows = m["table_rows_above_robots"]
        return (
            "Measured per robot and episode: " + "; ".join(parts) + ". "
            f"The table stands {rows[0]:.0f}-{rows[1]:.0f} rows above the robots and "
            f"sight_range = {m['sight_range']:.0f}; {_pct(m['robots_starting_out_of_sight'])} "
            "of the robots start with the table out of sight, so out-of-sight steps can rise "
            "or fall with behaviour."
        )
    if claim.id == "herding":
        raw, matched = cond
        return (
            _cmp("steps too far from colleagues per robot", m, "away", raw)
            + "; "
            + _cmp("per step moved", m, "away_per_step_moved", matched)
            + f". Steps moved: generation 0 {m['steps_moved.generation0']:.1f}, evolved "
            f"{m['steps_moved.evolved']:.1f} of {w.steps}. Generation-0 robots that stay in "
            "the start box are never away; eq. 8's S pays for every step moved (s_saturation "
            f"= {m['s_saturation']}), so evolution buys movement and with it spread: the S "
            "factor of F = (Bucket - A) x S - D outweighs Kaway. `--variant saturating-s` stops "
            "S growing past half the steps."
        )
    if claim.id == "som-settles":
        rate, vs = cond
        return (
            f"Fig. 10-like inputs (winner changes >= 2 times, then holds "
            f"{m['hold_iterations_k']:.0f} iterations): evolved {_pct(rate['value'])}, "
            f"generation 0 {_pct(_mean(m, 'event_rate.generation0'))} (p = {vs['p']:.3g}); "
            f"{m['seeds_with_events_evolved']:.0f} seeds have an event in the evolved team. "
            f"Inputs that settle before the cap of {m['cap']:.0f}: "
            f"{_pct(m['settled_fraction_evolved'])}. With the evolved parameters (frozen "
            "weights, constant input) the RNN's pattern is a fixed point for "
            f"{_pct(m['rnn_pattern_fixed_fraction'])} of the inputs, a cycle for "
            f"{_pct(m['rnn_pattern_periodic_fraction'])} and aperiodic for "
            f"{_pct(m['rnn_pattern_aperiodic_fraction'])}: a winner that converges needs a "
            "pattern that settles, and eq. 10 does not select for one."
        )
    return ""
