"""Draw the FFNN certificate's pose memory: the legs after the food and after the water reach
the nest from different sides, so a controller without memory leaves it the right way.

The FFNN of ``experiments/capi_doya_2005/pose_memory.py`` on one test episode of layout 0,
the fixed world beside the changing one (where the swap of food and water reverses the
layout's handedness and with it the rules' turns)::

    .venv/bin/python examples/ffnn_pose_memory.py --out docs/img/capi-doya/ffnn_pose_memory.png
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from evobrains.experiments.capi_doya_2005.certificates import certificate_for  # noqa: E402
from evobrains.interop import problem_for  # noqa: E402
from evobrains.seeding import held_out_seeds  # noqa: E402

LEG_COLOURS = {0: "tab:red", 1: "tab:blue"}  # the leg after food, after water


def draw(ax: plt.Axes, env: str, seed: int, window: tuple[int, int]) -> float:
    pr = problem_for(f"foraging-ffnn-{env}", seed=seed)
    tr = pr.trace(certificate_for("ffnn", pr.landmarks), int(held_out_seeds(seed, 1)[0]))
    lo, hi = window
    pose, visit = tr["pose"][lo:hi], tr["visit"][lo:hi]
    last = -1  # the last food or water visit: which leg each step is on
    for t in range(1, len(pose)):
        if visit[t - 1] in (0, 1):
            last = int(visit[t - 1])
        ax.plot(pose[t - 1 : t + 1, 0], pose[t - 1 : t + 1, 1], lw=0.8,
                color=LEG_COLOURS.get(last, "0.6"))  # fmt: skip
    phases = np.asarray(pr.landmarks)  # (1 or 3, 3, 2): the layout, swapped in the middle
    phase = phases[lo * len(phases) // len(tr["visit"])]
    for j, colour in enumerate(("red", "blue", "green")):
        ax.add_patch(plt.Circle(phase[j], 0.15, color=colour, alpha=0.3))
    ax.set_aspect("equal")
    ax.set_xlim(0, 5)
    ax.set_ylim(0, 5)
    order = "".join("FWN"[v] for v in visit[visit >= 0])
    gained = float(np.sum(tr["reward"][lo:hi]))
    ax.set_title(f"{env} world, layout {seed}, steps {lo}-{hi}: {gained:+.0f}\n{order[:40]}",
                 fontsize=8)  # fmt: skip
    return gained


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="ffnn_pose_memory.png")
    ap.add_argument("--seed", type=int, default=0, help="the run seed: its layout")
    args = ap.parse_args()
    fig, axes = plt.subplots(1, 2, figsize=(10, 5.2))
    # the fixed world's first 40 s; the changing world's middle third, food and water swapped
    for ax, env, window in zip(axes, ("fixed", "changing"), ((0, 800), (667, 1333))):
        draw(ax, env, args.seed, window)
    title = ("FFNN certificate, no memory unit: red legs after a food visit, blue after a "
             "water visit (landmarks: food red, water blue, nest green)")  # fmt: skip
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
