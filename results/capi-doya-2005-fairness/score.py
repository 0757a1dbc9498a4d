"""The fairness runs on their tuning layouts' 20 test episodes (layouts 100-109: no claim reads them).

Run from the repository root; prints a line per setting and writes scores.json beside this file.
"""
import json, sys
from pathlib import Path
import numpy as np
from evobrains.experiments.capi_doya_2005 import levels
from evobrains.seeding import held_out_seeds
root = Path("results/capi-doya-2005-fairness/runs")  # run from the repository root
out = {}
records = []
for d in sorted(root.glob("*-seed*")):
    if not (d / "best.json").is_file():
        continue
    name, seed = d.name.rsplit("-seed", 1)
    seed = int(seed)
    b = json.loads((d / "best.json").read_text())
    pr = levels.env_problem("changing", "ffnn" if name.startswith("ff") else "grnn", seed=seed)
    g = np.repeat(np.array(b["genome"])[None], 20, axis=0)
    f, c = pr.evaluate_visits(g, held_out_seeds(seed, 20)[:, None])
    alt = levels._alternation(c)
    info = json.loads((d / "run.json").read_text())
    out.setdefault(name, []).append((seed, float(f.mean()), alt, b["fitness"], info.get("wall_s", 0) / 60))
    records.append({"brain": "ffnn" if name.startswith("ff") else "grnn", "setting": name,
                 "seed": seed, "test_fitness": round(float(f.mean()), 4),
                 "nest_alternation": round(float(alt), 4), "selection_fitness": b["fitness"],
                 "wall_s": info.get("wall_s", 0)})
for name, rows in out.items():
    fs = [r[1] for r in rows]
    print(f"{name:8s} test mean {np.mean(fs):6.2f} | " + " ; ".join(
        f"s{s}: test {f:.2f} alt {a:.2f} sel {sf:.2f} ({w:.1f} min)" for s, f, a, sf, w in rows))
(root.parent / "scores.json").write_text(json.dumps(records, indent=1) + "\n")
