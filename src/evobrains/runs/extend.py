"""A longer run from a shorter one: ``resume_run(dir, generations=N)`` continues a run to N
generations in all. The result is the run a config with that total makes only when the
algorithm never reads its total, which each algorithm says (``total_dependence(params)``: ''
when it does not, else why); the others are refused before anything changes."""

from __future__ import annotations

from ..config import Config
from ..evolution import ALGORITHMS
from ..params import ConfigError
from .atomic import atomic_write_text
from .rundir import RunDir

__all__ = ["extended"]


def extended(rd: RunDir, config: Config, generations: int) -> Config:
    """The run's config with ``generations`` in all, written to its config.toml before any
    work, so that a kill after it resumes to the new total."""
    have = config.run.generations
    if isinstance(generations, bool) or not isinstance(generations, int) or generations < have:
        raise ConfigError(f"--generations: got {generations!r}; allowed: an integer >= the "
                          f"run's {have}")  # fmt: skip
    if generations == have:
        return config
    name = config.run.algorithm
    why = getattr(ALGORITHMS[name][1], "total_dependence", lambda p: "may read its total")
    reason = why(config.algorithm)
    if reason:
        raise ConfigError(
            f"--generations: got {generations}; allowed: {have}, the run's own: {name} "
            f"{reason}, so continuing it would not give the run a config with "
            f"generations = {generations} gives (start that run instead)"
        )
    longer = config.with_run(generations=generations)
    # a finished run's status first: killed after this, it is unfinished to run_jobs too
    rd.write_info({**rd.info(), "status": "running"})
    atomic_write_text(rd.config_path, longer.to_toml())
    return longer
