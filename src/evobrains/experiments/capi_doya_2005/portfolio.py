"""Portfolio variants: several searches per arm and seed, the reported genome chosen between
their reported genomes on the seed's selection episodes.

A portfolio's variant file names its members (``members``, variant_files.py): the variant
``strong-portfolio`` runs strong-sparse and strong-pool on every arm and seed (6.75 M episodes
a run of the changing LRNN), ``strong-portfolio-long`` (``--variant strong``)
strong-sparse-long and strong-pool (9.75 M). Each member search is an ordinary run directory
under ``searches/<member>/``; each chooses its own genome on the seed's 20 selection episodes
(``seeding.selection_seeds``), the same episodes for every member, so their best.json
``fitness`` values compare like with like. The portfolio reports the member whose genome passed
its alternation gate (when any did) with the higher of them, never reading the test or
confirmation episodes; ``runs/<arm>-seed<s>`` is a copy of that member's run directory, with
the choice and the episodes of every member in its best.json (``portfolio``), so the report
reads it like any other run. ``portfolio.json`` lists every choice. The report makes the
choices (:func:`choose`), for the seeds whose member searches have all finished: a reproduction
in progress, or an archive of one, reports those seeds.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

from ...runs.atomic import atomic_write_json
from ...runs.lock import LOCK_NAME
from ...runs.rundir import RunDir
from ...runs.runner import load_run_config

__all__ = ["member_dir", "choose", "choice_table"]


def member_dir(out_dir: Path, member: str, arm_id: str, seed: int) -> Path:
    return Path(out_dir) / "searches" / member / f"{arm_id}-seed{seed}"


def _reading(run: Path) -> dict[str, Any]:
    """What the choice reads of a member's run: its genome's selection fitness, whether that
    genome passed the gate, and the episodes the search spent."""
    best = json.loads((run / "best.json").read_text(encoding="utf-8"))
    config_episodes = int(load_run_config(RunDir(run)).evaluation.episodes)
    sel = best.get("selection", {})
    gate = sel.get("gate")
    return {
        "fitness": float(best["fitness"]),
        "gate_passed": gate is None or int(gate.get("passed", 0)) > 0,
        "episodes": int(best["evaluations"]) * config_episodes
        + int(sel.get("candidates", 0)) * int(sel.get("episodes", 0)),
    }


def choose(out_dir: Path, members: list[str], arm_ids: list[str], seeds: list[int]) -> list[dict]:
    """Copy each (arm, seed)'s chosen member run to ``runs/``; write portfolio.json.
    ``members``: the portfolio's member variants, in the order a tie goes to."""
    out_dir = Path(out_dir)
    rows = []
    for arm_id in arm_ids:
        for seed in seeds:
            runs = {m: member_dir(out_dir, m, arm_id, seed) for m in members}
            if not all((run / "best.json").is_file() for run in runs.values()):
                continue  # a member still running: no choice yet (a report shows the others)
            readings = {m: _reading(run) for m, run in runs.items()}
            gated = [m for m in members if readings[m]["gate_passed"]]
            pool = gated or list(members)
            chosen = max(pool, key=lambda m: readings[m]["fitness"])  # first of a tie
            total = sum(r["episodes"] for r in readings.values())
            choice = {"chosen": chosen, "members": readings, "episodes": total}
            run = out_dir / "runs" / f"{arm_id}-seed{seed}"
            _publish(member_dir(out_dir, chosen, arm_id, seed), run, choice)
            rows.append({"arm": arm_id, "seed": seed, **choice})
    atomic_write_json(out_dir / "portfolio.json", rows)
    return rows


def choice_table(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The report's view of :func:`choose`'s rows: per arm and seed, each member's genome's
    fitness on the selection episodes and whether it passed the gate, and the member chosen."""
    out = []
    for r in rows:
        row: dict[str, Any] = {"arm": r["arm"], "seed": r["seed"]}
        for m, reading in r["members"].items():
            gate = "yes" if reading["gate_passed"] else "no"
            row[f"{m}: selection, gate"] = f"{reading['fitness']:.2f}, {gate}"
        out.append({**row, "chosen": r["chosen"]})
    return out


def _publish(src: Path, dst: Path, choice: dict[str, Any]) -> None:
    """``dst`` becomes a copy of ``src`` whose best.json records the choice (written beside
    and renamed, so a crash leaves the old copy or the new one)."""
    tmp = dst.with_name(dst.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    shutil.copytree(src, tmp, ignore=shutil.ignore_patterns(LOCK_NAME))
    best = json.loads((tmp / "best.json").read_text(encoding="utf-8"))
    atomic_write_json(tmp / "best.json", {**best, "portfolio": choice})
    if dst.exists():
        shutil.rmtree(dst)
    tmp.rename(dst)
