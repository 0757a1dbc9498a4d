"""Run directories, atomic writes, checkpoints and the run loop with exact resume."""

from .checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from .rundir import METRICS_HEADER, RunDir
from .runner import RunResult, RunStopped, resume_run, run_experiment

__all__ = [
    "CheckpointError",
    "METRICS_HEADER",
    "RunDir",
    "RunResult",
    "RunStopped",
    "load_checkpoint",
    "resume_run",
    "run_experiment",
    "save_checkpoint",
]
