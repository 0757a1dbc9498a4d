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
``report.html``. ``evobrains report DIR`` rebuilds figures, claims and report from the saved
runs (:func:`build_report`). Walk-through: docs/zhang-arm.md.
"""

from __future__ import annotations

import csv
import io
import json
import time
from pathlib import Path
from typing import Any

from ...active.analysis import xy_coverage
from ...active.loop import ActiveParams, ActiveResult, run_method
from ...brains.mlp import MLPParams
from ...params import ConfigError
from ...runs.atomic import atomic_write_json, atomic_write_text
from ...worlds.arm import Arm, ArmParams
from ..claims import Claim, write_claims
from . import figures
from .claims import COVERAGE_AT, PRIMARY, READINGS, cells, check_claims

__all__ = ["reproduce", "build_report", "settings", "DEFAULT_SEEDS", "QUICK_SEEDS"]

PAPER = "zhang-arm"
DEFAULT_SEEDS = 8
QUICK_SEEDS = 4
RUN_METHODS = ("active", "passive", "pool", "generate", *READINGS)


def settings(quick: bool) -> dict[str, dict[str, Any]]:
    """The arm, loop and network params of a reproduction (quick: a small smoke budget)."""
    active = ActiveParams(budget=100, max_epochs=150) if quick else ActiveParams(budget=300)
    return {"arm": ArmParams().to_dict(), "active": active.to_dict(), "mlp": MLPParams().to_dict()}


# -- running -----------------------------------------------------------------------------------
def _csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return buf.getvalue()


def _save_run(run_dir: Path, res: ActiveResult) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run_dir / "rounds.csv", _csv(res.rounds))
    atomic_write_text(run_dir / "examples.csv", _csv(res.examples))
    atomic_write_json(
        run_dir / "run.json",
        {
            "summary": res.summary(),
            "rounds": res.rounds,
            "examples": res.examples,
            "query_order": res.query_order,
        },
    )


def _load_run(run_dir: Path) -> ActiveResult:
    d = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
    s = d["summary"]
    return ActiveResult(
        method=s["method"],
        seed=int(s["seed"]),
        rounds=d["rounds"],
        examples=d["examples"],
        queries=int(s["queries"]),
        teacher_calls=int(s["teacher_calls"]),
        wall_s=float(s["wall_s"]),
        query_order=d["query_order"],
    )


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
) -> list[Claim]:
    """Run every method for ``seeds`` seeds from ``seed_base``; measure and report the claims.

    Runs take seconds and run here: ``backend`` must be 'local' (``address`` and ``workers``,
    the Ray options of the other drivers, are accepted and unused)."""
    if backend != "local":
        raise ConfigError(
            f"--backend: got {backend!r}; allowed: 'local' for zhang-arm (a run takes seconds)"
        )
    from ...runs.progress import Progress

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = settings(quick)
    arm = Arm(ArmParams.from_dict(cfg["arm"], prefix="arm."))
    ap = ActiveParams.from_dict(cfg["active"], prefix="active.")
    mp = MLPParams.from_dict(cfg["mlp"], prefix="mlp.")
    seed_list = [seed_base + i for i in range(seeds)]
    t0 = time.perf_counter()
    jobs = [(m, s) for s in seed_list for m in RUN_METHODS]
    # a continued reproduction keeps every method run whose run.json (written last) is there;
    # an unfinished one has no checkpoints and starts again (the same seed: the same result)
    kept = {(m, s) for m, s in jobs if (out_dir / "runs" / f"{m}-seed{s}" / "run.json").is_file()}
    mode = "auto" if progress else "quiet"
    with Progress(len(jobs), PAPER, mode=mode, initial=len(kept)) as bar:
        if kept:
            bar.write(f"{PAPER}: {len(kept)} of {len(jobs)} method runs already done (kept)")
        for method, seed in jobs:
            if (method, seed) in kept:
                continue
            res = run_method(method, seed, arm=arm, params=ap, mlp=mp)
            _save_run(out_dir / "runs" / f"{method}-seed{seed}", res)
            bar.update(1, method=method, seed=seed, hand_mm=res.rounds[-1][PRIMARY])
    meta = {
        "paper": PAPER,
        "quick": quick,
        "seeds": seed_list,
        "methods": list(RUN_METHODS),
        "settings": cfg,
        "run_wall_s": time.perf_counter() - t0,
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
        m: [_load_run(out_dir / "runs" / f"{m}-seed{s}") for s in meta["seeds"]]
        for m in meta["methods"]
    }


def _analyse(out_dir: Path, meta: dict[str, Any]) -> tuple[list[Claim], Path]:
    cfg = meta["settings"]
    arm = Arm(ArmParams.from_dict(cfg["arm"], prefix="arm."))
    ap = ActiveParams.from_dict(cfg["active"], prefix="active.")
    runs = _load_all(out_dir, meta)
    claims, measured = check_claims(runs, arm, ap, meta["quick"])
    write_claims(out_dir / "claims.json", claims)

    rows = []
    for rs in runs.values():
        for r in rs:
            s = r.summary()
            s["xy_coverage"] = xy_coverage(cells(r), arm.p.grid_n, min(COVERAGE_AT, ap.budget))
            rows.append(s)
    atomic_write_text(out_dir / "results.csv", _csv(rows))
    atomic_write_json(out_dir / "results.json", rows)
    path = figures.write_report(out_dir, runs, measured, claims, rows, arm, ap, meta)
    return claims, path
