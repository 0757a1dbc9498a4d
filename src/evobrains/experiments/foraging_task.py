"""Registers the ``foraging`` task: Capi & Doya (2005)'s food-nest-water-nest foraging.

Config tables: ``[world]`` (:class:`~evobrains.worlds.foraging.ForagingParams`) and
``[brain]`` (:class:`~evobrains.brains.BrainParams`: ``name = "ffnn" | "elman" | "lrnn"``).
The fixed landmark layout comes from the run seed (``seeding.world_seed``), so every
worker that rebuilds the problem from the same config sees the same arena.
"""

from __future__ import annotations

from typing import Any

from ..brains import BrainParams
from ..worlds.foraging import ForagingParams, ForagingProblem
from .tasks import Task, register

__all__ = ["build", "check"]


def build(sections: dict[str, Any], seed: int) -> ForagingProblem:
    return ForagingProblem(sections["world"], sections["brain"], seed)


def check(config: Any) -> None:
    """Cross-section rules before anything is compiled or run: building the problem places
    the landmarks (a ConfigError when the placement rule cannot be met) and the layout."""
    build(config.sections, config.run.seed)


def figures(*, problem: ForagingProblem, config: Any, genome: Any, run_dir: Any) -> list:
    """The run report's figures: the best controller's path and activations on one fresh
    episode (the episode seed used by the reproduction's re-measurement)."""
    from .capi_doya_analysis import episode_stats, test_seeds
    from .capi_doya_figures import activations_figure, plot_trajectory, plt

    seed = int(test_seeds(config.run.seed, 1)[0])
    tr = problem.trace(genome, seed)
    st = episode_stats(tr)
    fig, ax = plt.subplots(figsize=(5.2, 5.6), layout="constrained")
    plot_trajectory(
        ax,
        tr,
        size=problem.world.arena_size,
        title=f"best {config.sections['brain'].name}: fitness {st['fitness']:.0f}",
    )
    caption = (
        "The best controller on one fresh episode: its path, the landmarks (at the "
        "start of the episode) and its visits numbered, green in sequence, red not."
    )
    changing = problem.world.environment == "changing"
    act = activations_figure(tr, changing=changing)
    return [("best_trajectory", fig, caption),
            ("best_activations", act, "The same episode over time: next goal, inputs, memory "
             "units (LRNN), wheel outputs; vertical lines mark visits.")]  # fmt: skip


register(
    Task(
        name="foraging",
        summary="Capi & Doya 2005: Cyber Rodent food-nest-water-nest foraging (ffnn, elman, lrnn)",
        sections={"world": ForagingParams, "brain": BrainParams},
        build=build,
        check=check,
        figures=figures,
    )
)
