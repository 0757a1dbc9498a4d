"""The simulated worlds, one package each; a world may import brains, never the reverse.

* :mod:`.foraging`: the Cyber Rodent food-nest-water-nest foraging world (Capi & Doya 2005):
  its params and spec sheet (``problem``), the per-agent physics (``physics``), the compiled
  brain rollout with its visit and memory counts (``brain_rollout``), the world stepped from
  outside (``stepping``), the statistics of episodes (``stats``), the ``[training]`` table
  (``training``) and the pure-Python twin (``reference``).
* :mod:`.transport`: collective table transport by a team of multinet robots (Zhang et al.):
  params and spec sheet (``problem``), the compiled grid physics and its step API
  (``physics``), the team's brain rollout (``brain_rollout``) and the pure-Python twin
  (``reference``).
* :mod:`.arm`: the RV-M1-like robot arm of Zhang et al.'s active learning: kinematics, the
  network's codes and the simulated teacher (``robot``).

Each package's ``__init__`` is its public API: import from ``evobrains.worlds.foraging``,
``evobrains.worlds.transport`` and ``evobrains.worlds.arm``.
"""
