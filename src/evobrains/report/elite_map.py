"""A quality-diversity run's map: its archive's elites over the behaviour descriptors.

What MAP-Elites and CMA-ME are for is the map, not one genome: where in the behaviour space
the search found controllers, and how fit each region's best is. The run's last checkpoint
holds the archive (written at the last generation, and at a clean stop); the algorithm is
rebuilt from it (:meth:`from_state`, no pickle: pyribs' CMA-ME replays what it was told) and
asked for its :meth:`elites`. Two descriptors give a heatmap, one a profile; with three,
each cell of the first two shows the best elite over the third.

An archived run (``evobrains archive``) has no checkpoint: the archive writes its map's
arrays beside its numbers instead (:data:`ELITES`, :func:`save_elites`: every filled cell's
fitness, descriptors and score count, without the genomes, a few KB where the checkpoint
takes MB), and the report reads those.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..evolution import ALGORITHMS, QualityDiversity
from ..params import ConfigError
from ..runs import RunDir, load_run_config
from ..runs.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from ..tasks import build_problem
from .figures import plt

__all__ = ["ELITES", "archive_figure", "save_elites"]

ELITES = "elites.npz"  # an archived run's map (the checkpoint's format: checksummed arrays)
_MAPPED = ("cell", "fitness", "descriptors", "counts")  # what a map needs of the elites


def _map_algorithm(config: Any) -> type | None:
    """The algorithm of a run whose search keeps a map; None for any other run (GAOT, the
    steady-state EA, an active-learning arm run, which has no algorithm)."""
    name = getattr(config.run, "algorithm", None)
    cls = ALGORITHMS[name][1] if name in ALGORITHMS else None
    return cls if isinstance(cls, type) and issubclass(cls, QualityDiversity) else None


def _elites(rd: RunDir, config: Any, problem: Any) -> tuple[dict[str, np.ndarray], int] | None:
    cls = _map_algorithm(config)
    if cls is None:
        return None
    if not rd.checkpoint_path.is_file():
        if not (rd.path / ELITES).is_file():
            return None
        arrays, meta = load_checkpoint(rd.path / ELITES)  # CheckpointError: one clear line
        if set(arrays) != set(_MAPPED) or not isinstance(meta.get("generation"), int):
            raise CheckpointError(f"checkpoint {rd.path / ELITES}: not an archive map")
        return arrays, meta["generation"]
    arrays, meta = load_checkpoint(rd.checkpoint_path)  # CheckpointError: one clear line
    try:
        algo = cls.from_state(problem.layout, config.algorithm, arrays, meta["algo"],
                              population=config.run.population,
                              generations=config.run.generations)  # fmt: skip
    except ConfigError:
        raise  # the algorithm cannot be built here (pyribs missing), whatever the checkpoint
    except (KeyError, ValueError) as e:
        raise CheckpointError(f"checkpoint {rd.checkpoint_path}: {e}") from None
    return algo.elites(), int(algo.generation)


def save_elites(run: Path, there: Path) -> bool:
    """Write the map of the finished run ``run`` (its last checkpoint's archive) to
    ``there``/:data:`ELITES`; False, writing nothing, for a run without a map (not a
    quality-diversity run, no readable checkpoint, or pyribs missing here)."""
    rd = RunDir(run)
    if not rd.checkpoint_path.is_file():
        return False
    config = load_run_config(rd)
    if _map_algorithm(config) is None:
        return False  # before the problem is built: most runs archived are not maps
    try:  # a map algorithm with a checkpoint: _elites gives its elites or raises
        e, generation = _elites(rd, config, build_problem(config.problem_spec()))
    except (CheckpointError, ConfigError):
        return False
    save_checkpoint(Path(there) / ELITES, {k: e[k] for k in _MAPPED},
                    {"generation": generation, "algorithm": config.run.algorithm})  # fmt: skip
    return True


def archive_figure(rd: RunDir, config: Any, problem: Any) -> tuple[Any, str] | None:
    """(figure, caption) of the run's archive at its last checkpoint (or, archived, its
    :data:`ELITES`); None for an algorithm without one (GAOT, the steady-state EA) or a run
    with neither; (None, why) for one that cannot be read: the rest of the report stands."""
    try:
        got = _elites(rd, config, problem)
    except (CheckpointError, ConfigError) as e:  # ConfigError: pyribs not installed here
        return None, f"No archive map: {e}."
    if got is None:
        return None
    e, generation = got
    bins, dims = config.algorithm.bins, config.algorithm.descriptors
    grid = np.full((bins,) * dims, np.nan)
    grid.flat[e["cell"]] = e["fitness"]
    names = list(getattr(problem, "descriptor_names", ()))
    names = names if len(names) == dims else [f"descriptor {k}" for k in range(dims)]
    filled = e["cell"].size
    fig, ax = plt.subplots(figsize=(5.8, 4.6), layout="constrained")
    if dims == 1:
        ax.bar((np.arange(bins) + 0.5) / bins, grid, width=1 / bins, color="tab:blue")
        ax.set_xlabel(names[0])
        ax.set_ylabel("elite fitness")
        ax.set_xlim(0, 1)
    else:
        best = np.fmax.reduce(grid, axis=tuple(range(2, dims))) if dims > 2 else grid
        im = ax.imshow(best.T, origin="lower", extent=(0, 1, 0, 1), aspect="auto",
                       cmap="viridis", interpolation="nearest")  # fmt: skip
        fig.colorbar(im, ax=ax, label="elite fitness")
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
    ax.set_title(f"archive at generation {generation}: {filled} of {bins**dims} cells")
    third = f", each cell the best over {names[2]}" if dims > 2 else ""
    caption = (
        f"The archive at the run's last checkpoint (generation {generation}): each cell's "
        f"elite fitness (its mean over the scores it has had), empty cells blank{third}; "
        f"{filled} of {bins**dims} cells filled, the fittest {np.max(e['fitness']):.2f}. "
        "Descriptors are in [0, 1] as the search reads them."
    )
    return fig, caption
