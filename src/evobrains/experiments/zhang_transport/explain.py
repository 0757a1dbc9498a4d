"""For every failing zhang-transport claim: what was measured and what may explain it."""

from __future__ import annotations

from ...worlds.transport import TransportProblem
from ..claims import Claim

__all__ = ["explain"]


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100 * v:.1f} %"


def _cmp(name: str, v: dict) -> str:
    return (
        f"{name}: generation 0 {v['generation0']:.3g}, evolved {v['evolved']:.3g} "
        f"(p = {v['p_generation0_greater']:.3g})"
    )


def explain(claim: Claim, problem: TransportProblem) -> str:
    """What was measured for a failing claim, and what may explain it (report text)."""
    m, w = claim.measured, problem.world
    if claim.id == "fitness-rises":
        return (
            f"Best fitness first/last per seed {m['best_first']} / {m['best_last']}, average "
            f"{m['mean_first']} / {m['mean_last']}; re-tested mean F "
            f"{m['retest_final_population_mean_F']:.2f} vs "
            f"{m['retest_generation0_mean_F']:.2f} for generation 0 (p = {m['p_greater']:.3g})."
        )
    if claim.id == "evolved-team-better":
        parts = [_cmp(k, v) for k, v in m.items() if k != "out_of_sight_possible"]
        o = m["out_of_sight_possible"]
        return (
            "Measured per robot and episode: " + "; ".join(parts) + ". "
            f"The table stands {o['table_rows_above_robots'][0]}-"
            f"{o['table_rows_above_robots'][1]} rows above the robots and sight_range = "
            f"{o['sight_range']}; {_pct(o['robots_starting_out_of_sight'])} of the robots start "
            "with the table out of sight, so out-of-sight steps can rise or fall with behaviour."
        )
    if claim.id == "herding":
        s = m["steps_moved"]
        return (
            _cmp("steps too far from colleagues per robot", m["away_per_robot"])
            + "; "
            + _cmp("per step moved", m["away_per_step_moved"])
            + f". Steps moved: generation 0 {s['generation0']:.1f}, evolved "
            f"{s['evolved']:.1f} of {w.steps}. Generation-0 robots that stay in the start box "
            "are never away; eq. 8's S pays for every step moved (s_saturation = "
            f"{m['s_saturation']}), so evolution buys movement and with it spread: the S factor "
            "of F = (Bucket - A) x S - D outweighs Kaway. `--variant saturating-s` stops S "
            "growing past half the steps."
        )
    if claim.id == "som-settles":
        return (
            f"Fig. 10-like inputs (winner changes >= 2 times, then holds "
            f"{m['hold_iterations_k']} iterations): evolved {_pct(m['event_rate_evolved'])}, "
            f"generation 0 {_pct(m['event_rate_generation0'])} (p = "
            f"{m['p_evolved_greater']:.3g}); {m['seeds_with_events_evolved']} seeds have an "
            f"event in the evolved team. Inputs that settle before the cap of {m['cap']}: "
            f"{_pct(m['settled_fraction_evolved'])}. With the evolved parameters (frozen "
            "weights, constant input) the RNN's pattern is a fixed point for "
            f"{_pct(m['rnn_pattern_fixed_fraction'])} of the inputs, a cycle for "
            f"{_pct(m['rnn_pattern_periodic_fraction'])} and aperiodic for "
            f"{_pct(m['rnn_pattern_aperiodic_fraction'])}: a winner that converges needs a "
            "pattern that settles, and eq. 10 does not select for one."
        )
    return ""
