"""Run directories, atomic writes, checkpoints, the run loop with exact resume (searches:
runner.py; arm runs of active learning: active_runner.py), and jobs (many whole runs, here or
as Ray tasks)."""

from .active_runner import load_active_result, resume_active, run_active
from .checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from .jobs import run_jobs
from .rundir import ACTIVE_METRICS_HEADER, METRICS_HEADER, RunDir
from .runner import RunResult, RunStopped, load_run_config, resume_run, run_experiment

__all__ = [
    "ACTIVE_METRICS_HEADER",
    "CheckpointError",
    "METRICS_HEADER",
    "RunDir",
    "RunResult",
    "RunStopped",
    "load_active_result",
    "load_checkpoint",
    "load_run_config",
    "resume_active",
    "resume_run",
    "run_active",
    "run_experiment",
    "run_jobs",
    "save_checkpoint",
]
