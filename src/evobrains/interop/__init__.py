"""The ecosystem: Gymnasium and PettingZoo environments, and evaluation for any optimizer.

* ``ForagingEnv`` / ``ForagingVectorEnv`` (Gymnasium), registered as
  ``evobrains/Foraging-v0`` when this module is imported:
  ``gymnasium.make("evobrains/Foraging-v0", environment="changing")``,
  ``gymnasium.make_vec("evobrains/Foraging-v0", num_envs=64)``.
* ``ForagingSB3VecEnv``: Stable-Baselines3's ``VecEnv`` over ``ForagingVectorEnv``
  (module ``sb3``; needs stable-baselines3, imported only when used).
* ``TransportEnv`` (PettingZoo ``ParallelEnv``), one agent per robot.
* ``BrainPolicy``: an evolved foraging genome as a policy on the environments' observations.
* ``evaluate_genomes``, ``genome_bounds``, ``problem_for``: the fitness function and box an
  outside ask/tell optimizer needs (also ``evobrains.evaluate_genomes``).

The environments need the ``interop`` extra (``pip install 'evobrains[interop]'``); without
it, using one raises a one-line ImportError that says so. The rest needs only the core.
See docs/interop.md and docs/optimizers.md.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "ForagingEnv",
    "ForagingVectorEnv",
    "ForagingSB3VecEnv",
    "TransportEnv",
    "BrainPolicy",
    "evaluate_genomes",
    "genome_bounds",
    "problem_for",
    "FORAGING_ID",
]

FORAGING_ID = "evobrains/Foraging-v0"

_LAZY = {
    "ForagingEnv": "foraging_env",
    "ForagingVectorEnv": "foraging_env",
    "ForagingSB3VecEnv": "sb3",
    "TransportEnv": "transport_env",
    "BrainPolicy": "policy",
    "evaluate_genomes": "optimize",
    "genome_bounds": "optimize",
    "problem_for": "optimize",
}


def _register() -> None:
    try:
        import gymnasium
    except ImportError:  # the extra is not installed: ForagingEnv will say so when used
        return
    if FORAGING_ID not in gymnasium.registry:
        gymnasium.register(
            id=FORAGING_ID,
            entry_point="evobrains.interop.foraging_env:ForagingEnv",
            vector_entry_point="evobrains.interop.foraging_env:ForagingVectorEnv",
            nondeterministic=False,
        )


_register()


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(list(globals()) + list(_LAZY))
