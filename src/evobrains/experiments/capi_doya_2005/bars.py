"""The levels a run's reported genome reaches (the bar: the sequence followed), read on its
confirmation episodes, and how far a count of seeds at the bar can be trusted.

A seed's level on 200 episodes still carries episode noise, and ten layouts are a sample of
layouts. So the bar count comes with two intervals: over episodes (each seed at the bar with
the probability its bootstrap over episodes gives, the count's 95 % range under those
probabilities) and over layouts (an exact binomial interval of the share).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...seeding import BOOTSTRAP, generator
from ..statistics import clopper_pearson
from .registry import REGISTRY

__all__ = [
    "LEVELS",
    "CONFIRM_EPISODES",
    "levels_for",
    "confirmations",
    "bar_probability",
    "bar_count",
]

CONFIRM_EPISODES = 200  # each reported genome's level and the brain comparisons read these


def _registry_bar() -> tuple[str, float, float]:
    """The bar as sequence-evolved states it in the registry: (name, fitness, alternation)."""
    where = {
        w["value"].split(".")[1]: w["threshold"]
        for w in REGISTRY.claim("sequence-evolved").conditions[0].spec["where"]
    }
    return ("bar", float(where["reported_fitness"]), float(where["reported_alternation"]))


# the levels of one run's reported genome: (name, least fitness, least nest alternation),
# highest first; "bar" is the sequence followed (the registry's sequence-evolved, so a rule
# has one home), "intermediate" progress (ours: fitness 12 with alternation 0.7)
LEVELS = (_registry_bar(), ("intermediate", 12.0, 0.7))
# LEVELS are set where an F-N-W-N cycle earns 4 (3 tactile units); with 2 tactile units the
# nest earns nothing and the same cycle 2 (scripted 11.9 against 23.6), so the same
# behaviour scores half and the fitness thresholds halve (docs/fidelity.md)
REWARD_SHARE = {"fixed": 1.0, "changing": 1.0, "2tactile": 0.5}


def levels_for(arm: str) -> tuple[tuple[str, float, float], ...]:
    """:data:`LEVELS` for ``arm`` (``<environment>-<brain>``), the fitness thresholds
    scaled by what a cycle of the sequence earns in its environment."""
    env = arm.split("-", 1)[0]
    if env not in REWARD_SHARE:
        raise ValueError(
            f"arm: got {arm!r}; allowed: <environment>-<brain> with an "
            f"environment of {sorted(REWARD_SHARE)}"
        )
    return tuple((name, f_min * REWARD_SHARE[env], a_min) for name, f_min, a_min in LEVELS)


def _level(fitness: float, alternation: float | None, arm: str) -> str:
    for name, f_min, a_min in levels_for(arm):
        if alternation is not None and fitness >= f_min and alternation >= a_min:
            return name
    return "below"


def confirmations(data: dict[str, Any]) -> list[dict[str, Any]]:
    """Each run's reported genome on its confirmation episodes (``claims.collect``'s
    ``confirm``: :func:`~evobrains.seeding.confirmation_seeds`, never the test episodes, nor
    those it was chosen or tuned on): mean fitness, its standard error, the nest alternation
    over all departures, the level (:data:`LEVELS`) and the probability of that level's bar
    under a bootstrap over the episodes (:func:`bar_probability`)."""
    out = []
    for arm, runs in data["runs"].items():
        for r in runs:
            c = r["confirm"]
            alt = c["nest_alternation"]
            out.append(
                {
                    "arm": arm,
                    "seed": int(r["seed"]),
                    "episodes": c["episodes"],
                    "fitness": c["fitness"],
                    "fitness_se": c["fitness_se"],
                    "nest_alternation": alt,
                    "level": _level(c["fitness"], None if np.isnan(alt) else alt, arm),
                    "p_bar": bar_probability(c, arm, seed=int(r["seed"])),
                }
            )
    return out


def bar_probability(confirm: dict[str, Any], arm: str, *, seed: int, n_boot: int = 2000) -> float:
    """The share of bootstrap resamples of the confirmation episodes on which the genome is
    at the bar (:data:`LEVELS`' first): how firmly one run's level is read, given its
    episodes. Its generator is a named stream of the run seed (``seeding.BOOTSTRAP``), so the
    same reading gives the same share."""
    f, dep = confirm["episode_fitness"], confirm["episode_departures"]
    _, f_min, a_min = levels_for(arm)[0]
    rng = generator(seed, BOOTSTRAP, 0, n_boot)
    idx = rng.integers(0, f.size, size=(n_boot, f.size))
    fit = f[idx].mean(axis=1)
    d = dep[idx].sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        alt = np.where(d[:, 0] > 0, d[:, 1] / d[:, 0], np.nan)
    return float(np.mean((fit >= f_min) & (alt >= a_min)))


def bar_count(confirmed: list[dict[str, Any]], arm: str, *, n_draws: int = 20000) -> dict:
    """The seeds of ``arm`` at the bar on their confirmation episodes, with the count's 95 %
    range over episode noise (each seed at the bar with its ``p_bar``: a Poisson-binomial,
    drawn) and the share's exact 95 % interval over layouts."""
    rows = [c for c in confirmed if c["arm"] == arm]
    at = sum(c["level"] == "bar" for c in rows)
    p = np.array([c.get("p_bar", float(c["level"] == "bar")) for c in rows])
    rng = generator(len(rows), BOOTSTRAP, 1, n_draws)
    draws = (rng.random((n_draws, p.size)) < p).sum(axis=1) if p.size else np.zeros(1)
    lo, hi = clopper_pearson(at, len(rows))
    return {
        "arm": arm,
        "seeds": len(rows),
        "at_bar": int(at),
        "expected": float(p.sum()),
        "episodes_low": int(np.quantile(draws, 0.025)),
        "episodes_high": int(np.quantile(draws, 0.975)),
        "layouts_low": lo,
        "layouts_high": hi,
    }
