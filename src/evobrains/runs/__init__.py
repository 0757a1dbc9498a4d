"""Run directories, atomic writes, checkpoints, the run loop with exact resume, and jobs
(many whole runs, here or as Ray tasks)."""

from .checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from .jobs import run_jobs
from .rundir import METRICS_HEADER, RunDir
from .runner import RunResult, RunStopped, load_run_config, resume_run, run_experiment

__all__ = [
    "CheckpointError",
    "METRICS_HEADER",
    "RunDir",
    "RunResult",
    "RunStopped",
    "load_checkpoint",
    "load_run_config",
    "resume_run",
    "run_experiment",
    "run_jobs",
    "save_checkpoint",
]
