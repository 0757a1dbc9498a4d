"""For every failing zhang-transport claim: what was measured and what may explain it."""

from __future__ import annotations

import numpy as np

from ...worlds.transport import TransportProblem
from ..claims import Claim

__all__ = ["explain"]


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100 * v:.1f} %"


def _num(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.2f}"


def explain(claim: Claim, problem: TransportProblem) -> str:
    """What was measured for a failing claim, and what may explain it (report text)."""
    m, w = claim.measured, problem.world
    if claim.id == "fitness_rises":
        return (
            f"Best fitness first/last per seed {m['best_first']} / {m['best_last']}, average "
            f"{m['mean_first']} / {m['mean_last']}; re-tested mean F "
            f"{m['retest_final_population_mean_F']:.2f} vs "
            f"{m['retest_generation0_mean_F']:.2f} for generation 0 (p = {m['p_greater']:.3g})."
        )
    if claim.id == "evolved_team_better":
        parts = [
            f"{k}: generation 0 {v['generation0']:.2f}, evolved {v['evolved']:.2f} "
            f"(p = {v['p_generation0_greater']:.3g})"
            for k, v in m.items()
            if k != "out_of_sight_possible"
        ]
        o = m["out_of_sight_possible"]
        inside = o["out_of_sight_in_those_episodes"]
        other = o["out_of_sight_in_other_episodes"]
        return (
            "Measured per robot and episode: " + "; ".join(parts) + ". "
            f"The table is out of sight only farther than sight_range = {w.sight_range} cells; "
            f"it stands {w.table_gap + 1}-{w.table_gap + w.start_rows} rows above the robots, so "
            f"only {_pct(o['robots_starting_out_of_sight'])} of the robots start out of sight "
            f"(the table more than {w.sight_range} columns to the side; "
            f"{_pct(o['episodes_with_a_robot_starting_out_of_sight'])} of the episodes). "
            "Out-of-sight steps are rare and concentrated in those layouts (mean per robot "
            f"there: generation 0 {_num(inside['generation0'])}, evolved "
            f"{_num(inside['evolved'])}; in the other episodes generation 0 "
            f"{_num(other['generation0'])}, evolved {_num(other['evolved'])}), so with this "
            "geometry the Ksight term is rarely active and the test has little power. The paper "
            "gives no sight range or arena size; the failure says more about the geometry than "
            "about evolution."
        )
    if claim.id == "som_settles":
        per = m["capped_winner_cycle_periods"]
        return (
            f"{_pct(m['settled_fraction'])} of the evolved teams' inputs settle (the same winner "
            f"{m['settle_iterations']} iterations in a row) before the cap of {m['cap']}; "
            f"{_pct(m['oscillated_before_settling'])} of those changed winner first, and "
            f"{_pct(m['settled_in_first_5_steps'])} of them fall in an episode's first 5 steps, "
            "while the SOM is still at its initial weights. Of robot 0's capped inputs, "
            f"{_pct(m['capped_winner_cycle_fraction'])} end in a cycle of winners (counts by "
            f"period 0 = aperiodic, 1..6: {per}); the others keep changing winner. The SOM "
            "learns at every RNN update, as the paper says, so it follows the RNN's patterns "
            "rather than lumping them. With the evolved parameters (frozen weights, constant "
            "input) the RNN's pattern reaches a fixed point for "
            f"{_pct(m['rnn_pattern_fixed_fraction'])} of the inputs, a cycle for "
            f"{_pct(m['rnn_pattern_periodic_fraction'])} and is aperiodic for "
            f"{_pct(m['rnn_pattern_aperiodic_fraction'])}. A single final winner (Fig. 10) needs "
            "the pattern to settle, which these (mostly chaotic, see rnn_chaotic) dynamics do "
            "not do within the cap; the settle test itself was checked by hand and is not "
            "the cause."
        )
    if claim.id == "rnn_chaotic":
        lam = [round(v, 3) for v in m["lyapunov_evolved"]]
        lam_l = [round(v, 3) for v in m["lyapunov_evolved_learned_weights"]]
        logk = [round(v, 2) for v in m["log_k_evolved"]]
        text = (
            "Largest Lyapunov exponent per RNN iteration, mean over the inputs of one test "
            f"episode per seed: {lam} with the initial (genome) weights (95 % interval of the "
            f"mean {[round(v, 3) for v in m['ci95']]}), {lam_l} with robot 0's weights after "
            "the episode's Hebbian learning; positive for "
            f"{_pct(m['evolved_fraction_inputs_positive'])} of the inputs with the initial "
            f"weights (generation 0: mean {m['lyapunov_generation0_mean']:.3f}, "
            f"{_pct(m['generation0_fraction_positive'])} positive). When every neuron saturates "
            "(x = 0 or 1) the traces only decay and the exponent is log k (evolved: "
            f"{logk}), its floor. Evolution selects for behaviour, not for chaos: nothing in "
            "eq. 10 rewards a positive exponent."
        )
        at_floor = int(np.sum(np.isclose(lam_l, logk, atol=0.01)))
        if at_floor:
            text += (
                f" With the learned weights the exponent is log k on {at_floor} of "
                f"{len(logk)} seeds: after an "
                "episode of eq. 3 (co-active neurons strengthen their links, whatever their "
                "sign) every neuron saturates there and the chaos is gone."
            )
        return text
    return ""
