"""Reproduce Zhang et al., sec. 2: the robot arm that generates its own training examples.

``evobrains reproduce zhang-arm [--seeds N] [--out DIR] [--quick]`` runs, for every seed, the
active learning loop of Fig. 4 and three baselines under the same training schedule
(:mod:`evobrains.active.loop`): ``active`` (GA creation + critical selection), ``generate``
(GA creation, random choice), ``pool`` (critical selection from the 1000 known targets) and
``passive`` (random grid points), and two other readings of the paper's method as named
variants (:data:`evobrains.active.VARIANTS`): ``active-novelty`` (a GA of several generations
whose fitness is the distance from the training inputs) and ``active-config`` (keep the
candidates whose joint angles the training set lacks). It then measures the paper's claims
(plus one labelled extra claim per variant), draws the learning curves, the Fig. 5 exploration
map and the configuration-space view, and writes ``claims.json`` and a self-contained
``report.html``. Each method and seed is an ordinary arm run directory,
``DIR/runs/<method>-seed<s>/`` (:mod:`evobrains.runs.active_runner`: config.toml, metrics.csv,
checkpoint, result.json), so a continued reproduction keeps the finished runs and resumes the
others from their checkpoints. ``evobrains report DIR`` rebuilds figures, claims and report
from the run directories (:func:`build_report`). Walk-through: docs/zhang-arm.md.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

from ...active import ActiveParams, ActiveResult
from ...active.analysis import xy_coverage
from ...brains.mlp import MLPParams
from ...config import ArmConfig, ArmRunSettings
from ...params import ConfigError
from ...runs.active_runner import (
    active_run_state,
    load_active_result,
    rows_csv,
    run_or_resume_active,
)
from ...runs.atomic import atomic_write_json, atomic_write_text
from ...worlds.arm import Arm, ArmParams
from ..claims import Claim, write_claims
from . import figures
from .claims import COVERAGE_AT, PRIMARY, READINGS, cells, check_claims

__all__ = [
    "reproduce",
    "build_report",
    "settings",
    "methods",
    "VARIANTS",
    "DEFAULT_VARIANT",
    "DEFAULT_SEEDS",
    "QUICK_SEEDS",
]

PAPER = "zhang-arm"
DEFAULT_SEEDS = 10
QUICK_SEEDS = 4

# The learner chosen on passive learning alone (docs/fidelity.md (robot arm), "choosing the
# learner"), before any active run was looked at: online backprop with Fahlman's flat-spot
# offset, 100 hidden units; a round ends when at most 5 % of the training outputs are on the
# wrong side of 0.5 (Fig. 4's "acceptable level"), or after 200 epochs.
FAIR_MLP: dict[str, Any] = {
    "hidden": 100,
    "learning_rate": 0.02,
    "momentum": 0.9,
    "flat_spot": 0.1,
    "update": "online",
}
FAIR_ACTIVE: dict[str, Any] = {
    "max_epochs": 200,
    "accept": "bit_rate",
    "tolerance": 0.05,
    "candidates": 50,
    "mutation": "redraw",
    # "the selection component seeks critical examples in the configuration space": the
    # error of the decoded joint angles (the squared error of the output code is the
    # method 'active-squared' beside it)
    "error_kind": "angle",
}
# The mutation reaches of the locality-efficiency trade-off (one point each), as changes of
# the fair test's ActiveParams; the fair test's own reach is one of them.
REACHES: dict[str, dict[str, Any]] = {
    "reach-1": {"mutation": "step", "mutation_step": 1},
    "reach-3": {"mutation": "step", "mutation_step": 3},
    "reach-redraw": {"mutation": "redraw", "mutation_step": 1},
}
AS_READ_METHODS: dict[str, tuple[str, dict[str, Any], dict[str, Any]]] = {
    "active": ("active", {}, {}),
    "passive": ("passive", {}, {}),
    "pool": ("pool", {}, {}),
    "generate": ("generate", {}, {}),
    **{v: (v, {}, {}) for v in READINGS},
}
# Named variants: settings (changes of the class defaults, which are the reading as first
# made) and the runs per seed: name -> (method, ActiveParams changes, MLPParams changes).
VARIANTS: dict[str, dict[str, Any]] = {
    "fair": {
        "note": "the fair test: a learner chosen on passive learning alone that fits (online "
        "backprop, 100 hidden units, rounds ended by the acceptance test), a GA whose mutation "
        "redraws a coordinate, 50 candidates per round, critical = largest joint-angle error; "
        "beside it, active and passive "
        "learning with the settings as first read (as-read-*)",
        "mlp": FAIR_MLP,
        "active": FAIR_ACTIVE,
        "methods": {
            "active": ("active", {}, {}),
            "passive": ("passive", {}, {}),
            "pool": ("pool", {}, {}),
            "generate": ("generate", {}, {}),
            "active-squared": ("active", {"error_kind": "squared"}, {}),
            **{r: ("active", ch, {}) for r, ch in REACHES.items() if r != "reach-redraw"},
            "as-read-active": ("active", "as-read", "as-read"),
            "as-read-passive": ("passive", "as-read", "as-read"),
        },
    },
    "as-read": {
        "note": "the settings as first read (20 hidden units, full-batch backprop at learning "
        "rate 2.0, one-cell mutation, 20 candidates): the learner cannot fit",
        "mlp": {},
        "active": {},
        "methods": AS_READ_METHODS,
    },
}
DEFAULT_VARIANT = "fair"


def settings(quick: bool, variant: str = DEFAULT_VARIANT) -> dict[str, dict[str, Any]]:
    """The arm, loop and network params of a reproduction (quick: a small smoke budget)."""
    v = VARIANTS[variant]
    budget = {"budget": 100, "max_epochs": 100} if quick else {"budget": 300}
    active = ActiveParams().replace(**{**v["active"], **budget})
    return {
        "arm": ArmParams().to_dict(),
        "active": active.to_dict(),
        "mlp": MLPParams().replace(**v["mlp"]).to_dict(),
    }


def methods(variant: str) -> dict[str, tuple[str, dict[str, Any], dict[str, Any]]]:
    """The runs per seed of ``variant``: name -> (method, ActiveParams and MLPParams changes
    of the variant's settings; ``"as-read"``: the as-read settings, same budget)."""
    return VARIANTS[variant]["methods"]


def _job_params(
    cfg: dict[str, dict[str, Any]], quick: bool, spec: tuple[str, Any, Any]
) -> tuple[str, ActiveParams, MLPParams]:
    """The run's method and params; a named reading (``active-novelty``, ...) becomes its base
    method with its options written out, so that the run's config.toml says all it ran."""
    method, a_ch, m_ch = spec
    ap = ActiveParams.from_dict(cfg["active"], prefix="active.")
    mp = MLPParams.from_dict(cfg["mlp"], prefix="mlp.")
    if a_ch == "as-read":
        base = settings(quick, "as-read")
        ap = ActiveParams.from_dict(base["active"], prefix="active.").replace(budget=ap.budget)
        mp = MLPParams.from_dict(base["mlp"], prefix="mlp.")
    else:
        ap, mp = ap.replace(**a_ch), mp.replace(**m_ch)
    if method in READINGS:
        method, changes = READINGS[method]
        ap = ap.replace(**changes)
    return method, ap, mp


def _method_settings(cfg: dict[str, dict[str, Any]], quick: bool, spec: tuple) -> dict:
    method, ap, mp = _job_params(cfg, quick, spec)
    return {"method": method, "active": ap.to_dict(), "mlp": mp.to_dict()}


def _job_config(
    name: str, seed: int, cfg: dict[str, dict[str, Any]], quick: bool, spec: tuple, variant: str
) -> ArmConfig:
    """The run of method ``name`` (a key of :func:`methods`) and ``seed``, as an arm config."""
    method, ap, mp = _job_params(cfg, quick, spec)
    run = ArmRunSettings(
        seed=seed,
        method=method,
        description=f"{PAPER} {variant}{' (quick)' if quick else ''}: {name}",
    )
    arm = ArmParams.from_dict(cfg["arm"], prefix="arm.")
    return ArmConfig(run, arm, ap, mp, name=f"{PAPER} {variant}")


def _run_dir(out_dir: Path, name: str, seed: int) -> Path:
    return Path(out_dir) / "runs" / f"{name}-seed{seed}"


def _run_job(job: tuple[str, int, ArmConfig, str]) -> str:
    """One method run into its run directory (run, resumed or kept); its last hand error."""
    _, _, config, path = job
    res = run_or_resume_active(config, path, progress="quiet")
    return f"{res.rounds[-1][PRIMARY]:.1f}"


# -- running -----------------------------------------------------------------------------------
def _legacy(path: Path) -> bool:
    """A method run of a reproduction made before runs were run directories: its
    own run.json with rounds and examples, no config.toml. Kept and read as it is."""
    if (path / "config.toml").exists() or not (path / "run.json").is_file():
        return False
    return "summary" in json.loads((path / "run.json").read_text(encoding="utf-8"))


def _load_run(path: Path, name: str) -> ActiveResult:
    res = load_active_result(path, file="run.json" if _legacy(path) else "result.json")
    res.method = name  # the run's config names the base method; the study names the run
    return res


def _pool_context() -> dict:
    """The method runs' process pool: forked on Linux (a run takes seconds, and the lock
    module's fork hook ties each child to this process and closes its copies of our locks),
    spawned elsewhere with the same tie, so that a kill of this process, SIGKILL included,
    leaves no worker behind whatever the platform's default start method."""
    import multiprocessing
    import sys

    from ...runs.lock import exit_with_parent

    if sys.platform == "linux":
        return {"mp_context": multiprocessing.get_context("fork")}
    return {
        "mp_context": multiprocessing.get_context("spawn"),
        "initializer": exit_with_parent,
        "initargs": (os.getpid(),),
    }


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
    variant: str = DEFAULT_VARIANT,
) -> list[Claim]:
    """Run every method of ``variant`` for ``seeds`` seeds from ``seed_base``; measure and
    report the claims.

    Runs take seconds and run here, ``workers`` processes at once (0: one per core);
    ``backend`` must be 'local' (``address`` is accepted and unused)."""
    if backend != "local":
        raise ConfigError(
            f"--backend: got {backend!r}; allowed: 'local' for zhang-arm (a run takes seconds)"
        )
    if variant not in VARIANTS:
        raise ConfigError(f"--variant: got {variant!r}; allowed: {', '.join(VARIANTS)}")
    from concurrent.futures import ProcessPoolExecutor

    from ...runs.progress import Progress

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = settings(quick, variant)
    specs = methods(variant)
    seed_list = [seed_base + i for i in range(seeds)]
    t0 = time.perf_counter()
    jobs = [
        (m, s, _job_config(m, s, cfg, quick, specs[m], variant), str(_run_dir(out_dir, m, s)))
        for s in seed_list
        for m in specs
    ]
    # a continued reproduction keeps every finished method run; an unfinished one resumes
    # from its checkpoint (to the same result as a run never stopped)
    done = {
        (j[0], j[1])
        for j in jobs
        if _legacy(Path(j[3])) or active_run_state(j[2], j[3]) == "finished"
    }
    todo = [j for j in jobs if (j[0], j[1]) not in done]
    n_workers = workers if workers > 0 else (os.cpu_count() or 1)
    mode = "auto" if progress else "quiet"
    with Progress(len(jobs), PAPER, mode=mode, initial=len(done)) as bar:
        if done:
            bar.write(f"{PAPER}: {len(done)} of {len(jobs)} method runs already done (kept)")
        if n_workers == 1 or len(todo) <= 1:
            for job in todo:
                bar.update(1, method=job[0], seed=job[1], hand_mm=_run_job(job))
        else:
            with ProcessPoolExecutor(min(n_workers, len(todo)), **_pool_context()) as pool:
                for job, hand in zip(todo, pool.map(_run_job, todo)):
                    bar.update(1, method=job[0], seed=job[1], hand_mm=hand)
    meta = {
        "paper": PAPER,
        "quick": quick,
        "variant": variant,
        "variant_note": VARIANTS[variant]["note"],
        "seeds": seed_list,
        "methods": list(specs),
        "method_settings": {m: _method_settings(cfg, quick, specs[m]) for m in specs},
        "settings": cfg,
        "run_wall_s": time.perf_counter() - t0,
        "workers": n_workers,
        "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }
    atomic_write_json(out_dir / "reproduce.json", meta)
    claims, _ = _analyse(out_dir, meta)
    return claims


def build_report(out_dir: str | Path) -> Path:
    """Rebuild figures, ``claims.json`` and ``report.html`` from a reproduction's saved runs."""
    out_dir = Path(out_dir)
    meta = json.loads((out_dir / "reproduce.json").read_text(encoding="utf-8"))
    return _analyse(out_dir, meta)[1]


def _load_all(out_dir: Path, meta: dict[str, Any]) -> dict[str, list[ActiveResult]]:
    return {
        m: [_load_run(_run_dir(out_dir, m, s), m) for s in meta["seeds"]] for m in meta["methods"]
    }


def _analyse(out_dir: Path, meta: dict[str, Any]) -> tuple[list[Claim], Path]:
    cfg = meta["settings"]
    arm = Arm(ArmParams.from_dict(cfg["arm"], prefix="arm."))
    ap = ActiveParams.from_dict(cfg["active"], prefix="active.")
    runs = _load_all(out_dir, meta)
    claims, measured = check_claims(runs, arm, ap, meta["quick"], meta)
    write_claims(out_dir / "claims.json", claims)

    rows = []
    for rs in runs.values():
        for r in rs:
            s = r.summary()
            s["xy_coverage"] = xy_coverage(cells(r), arm.p.grid_n, min(COVERAGE_AT, ap.budget))
            rows.append(s)
    atomic_write_text(out_dir / "results.csv", rows_csv(rows))
    atomic_write_json(out_dir / "results.json", rows)
    path = figures.write_report(out_dir, runs, measured, claims, rows, arm, ap, meta)
    return claims, path
