"""``evobrains reproduce zhang-transport``: Zhang et al., sec. 3-4, collective table transport.

The method, as the paper runs it: a homogeneous team of 4 robots (one multinet brain cloned
into each, every clone learning on its own) is evolved by the steady-state EA of eq. 11 (5 %
replaced per round; one round = one "generation", 5 offspring at population 100) on the
fitness of eq. 10; then the evolved team's paths (Fig. 8), the best and average fitness per
generation (Fig. 9) and the SOM winner while the RNN settles (Fig. 10) are shown. We add four
measured claims (fitness rises, evolved teams better, herding, SOM settling after
oscillation), the largest Lyapunov exponent of the recurrent layer before and after evolution
and lifetime learning as a measurement, and an animation.

"Generation 0" is the EA's initial population, redrawn from the run seed exactly as the EA
drew it. Comparisons use fresh test episodes that no run saw (generation number 10**6).
"""

from __future__ import annotations

from pathlib import Path

from ...config import load_config
from ...params import ConfigError
from ...runs import run_jobs
from ...runs.atomic import atomic_write_json
from ..claims import Claim, write_claims
from . import claims as measure
from . import figures

__all__ = ["reproduce", "build_report", "DEFAULT_SEEDS", "QUICK_SEEDS", "VARIANTS"]

DEFAULT_SEEDS = 5
QUICK_SEEDS = 2
PRESET = "transport-paper"
QUICK = ["population=30", "generations=40", "evaluation.episodes=2"]
# named readings (``--variant``): "saturating-s" caps eq. 8's S at half the steps, so the
# fitness stops paying for movement past 25 of 50 steps (herding's fair test)
VARIANTS = {"paper": [], "saturating-s": ["world.s_saturation=0.5"]}


def reproduce(
    out_dir: Path,
    *,
    seeds: int,
    seed_base: int,
    quick: bool,
    backend: str = "local",
    progress: bool = True,
    address: str = "",
    workers: int = 0,
    variant: str = "paper",
) -> list[Claim]:
    """Evolve one team per seed (``backend`` 'ray': the seeds side by side on the cluster at
    ``address`` with ``workers`` CPUs), then measure and report (:func:`build_report`)."""
    out_dir = Path(out_dir)
    if variant not in VARIANTS:
        raise ConfigError(f"--variant: got {variant!r}; allowed: {', '.join(VARIANTS)}")
    overrides = VARIANTS[variant] + (QUICK if quick else [])
    seed_list = [seed_base + s for s in range(seeds)]
    jobs = [(load_config(PRESET, overrides, seed=s), out_dir / f"paper-seed{s}") for s in seed_list]
    atomic_write_json(
        out_dir / "reproduce.json",
        {
            "paper": "zhang-transport",
            "seeds": seed_list,
            "quick": quick,
            "backend": backend,
            "variant": variant,
            "overrides": list(overrides),
        },
    )
    run_jobs(jobs, backend=backend, progress=progress, address=address, workers=workers)
    return build_report(out_dir)


def build_report(out_dir: Path) -> list[Claim]:
    """Claims, figures and report.html from the run directories alone (no evolution)."""
    out_dir = Path(out_dir)
    data = measure.collect(out_dir)
    claims = measure.check_claims(data)
    write_claims(out_dir / "claims.json", claims)
    extra = measure.lyapunov_measurement(data)
    atomic_write_json(out_dir / "measurements.json", extra)
    figs = figures.draw_all(out_dir, data)
    figures.write_report(
        out_dir, data, claims, figs, method=__doc__.split("\n\n")[1], measurements=extra
    )
    return claims
