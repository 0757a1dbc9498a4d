"""Train a foraging policy with PPO (Stable-Baselines3) or RecurrentPPO (sb3-contrib).

The policy learns on ``ForagingSB3VecEnv``: n episodes of the compiled foraging world stepped
together, behind SB3's ``VecEnv`` interface, with the float32 ``Box(-1, 1)`` action box SB3
expects (wheel output = (a + 1) / 2). The world is a preset's (by default the LRNN changing
world of Capi & Doya 2005, food and water swapping at T/3 and back at 2T/3). After training,
the deterministic policy is scored on the test episodes ``examples/cma_foraging.py`` scores
its best genome on (``seeding.episode_seeds(seed, 10**6, [0], test_episodes)``); an episode's
return is the native fitness. Needs stable-baselines3 (and sb3-contrib for ``--algo
recurrent``)::

    python examples/sb3_ppo_foraging.py --budget 1000000            # environment steps
    python examples/sb3_ppo_foraging.py --algo recurrent --budget 200000

Set to one thread of torch and numba by default (``--threads``), so that a run takes one core.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

THREADS = "1"
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, THREADS)

import numpy as np  # noqa: E402

from evobrains.config import load_config  # noqa: E402
from evobrains.seeding import episode_seeds  # noqa: E402

try:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
except ImportError:  # pragma: no cover - depends on the install
    raise SystemExit("this example needs stable-baselines3: pip install -e '.[sb3]'") from None

from evobrains.interop import ForagingVectorEnv  # noqa: E402
from evobrains.interop.sb3 import ForagingSB3VecEnv  # noqa: E402

TEST_GENERATION = 10**6  # episode seeds no search generation draws (as examples/cma_foraging.py)


def world_of(preset: str, **overrides: Any) -> dict[str, Any]:
    """The preset's foraging world as keyword arguments of the environments."""
    return {**load_config(preset).problem_spec().sections["world"], **overrides}


def make_model(algo: str, env: Any, seed: int, n_steps: int) -> Any:
    batch = min(256, n_steps * env.num_envs)  # a smoke run's rollout may be smaller
    common = {"n_steps": n_steps, "batch_size": batch, "seed": seed, "verbose": 0}
    if algo == "ppo":
        return PPO("MlpPolicy", env, **common)
    try:
        from sb3_contrib import RecurrentPPO
    except ImportError:  # pragma: no cover - depends on the install
        raise SystemExit("--algo recurrent needs sb3-contrib: pip install sb3-contrib") from None
    return RecurrentPPO("MlpLstmPolicy", env, **common)


def test_fitness(model: Any, world: dict[str, Any], seed: int, episodes: int) -> np.ndarray:
    """(episodes,) returns (native fitness) of the deterministic policy on the test seeds."""
    seeds = episode_seeds(seed, TEST_GENERATION, np.arange(1), episodes)[0]
    venv = ForagingVectorEnv(episodes, run_seed=seed, action_box="symmetric", **world)
    obs, _ = venv.reset(seed=[int(s) for s in seeds])
    ret, state = np.zeros(episodes), None
    start = np.ones(episodes, dtype=bool)
    while True:
        act, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
        obs, r, _, trunc, _ = venv.step(act)
        ret += r
        start[:] = False
        if trunc.all():
            return ret


def run(
    algo: str = "ppo",
    *,
    preset: str = "foraging-lrnn-changing",
    budget: int = 1_000_000,
    num_envs: int = 16,
    n_steps: int = 256,
    seed: int = 0,
    test_episodes: int = 20,
    verbose: bool = True,
    **world_overrides: Any,
) -> dict[str, Any]:
    """Train ``algo`` for ``budget`` environment steps; score it on ``test_episodes``."""
    torch.set_num_threads(int(os.environ.get("OMP_NUM_THREADS", THREADS)))
    world = world_of(preset, **world_overrides)
    env = VecMonitor(ForagingSB3VecEnv(num_envs, run_seed=seed, **world))
    env.seed(seed)
    model = make_model(algo, env, seed, n_steps)
    t0 = time.perf_counter()
    model.learn(total_timesteps=budget)
    train_s = time.perf_counter() - t0
    steps = int(model.num_timesteps)
    ep_len = int(round(world["lifetime"] / world["control_period"]))
    train_ret = [float(e["r"]) for e in model.ep_info_buffer]
    fit = test_fitness(model, world, seed, test_episodes)
    out = {
        "algo": algo,
        "steps": steps,
        "episodes": steps // ep_len,
        "train_s": train_s,
        "last_train_return": float(np.mean(train_ret)) if train_ret else float("nan"),
        "test_fitness": float(fit.mean()),
        "test_sd": float(fit.std()),
    }
    if verbose:
        print(
            f"{algo}: {steps} steps ({out['episodes']} episodes) in {train_s:.0f} s; training "
            f"return (last {len(train_ret)} episodes) {out['last_train_return']:.2f}; test "
            f"fitness over {test_episodes} episodes {out['test_fitness']:.2f} "
            f"+- {out['test_sd']:.2f}"
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--algo", choices=("ppo", "recurrent"), default="ppo")
    ap.add_argument("--preset", default="foraging-lrnn-changing", help="its world is used")
    ap.add_argument("--budget", type=int, default=1_000_000, help="environment steps to train")
    ap.add_argument("--num-envs", type=int, default=16)
    ap.add_argument("--n-steps", type=int, default=256, help="steps per env per update")
    ap.add_argument("--seed", type=int, default=0, help="run seed (layout, episodes, torch)")
    ap.add_argument("--test-episodes", type=int, default=20)
    ap.add_argument("--lifetime", type=float, default=None, help="episode length in s (smoke)")
    a = ap.parse_args()
    extra = {} if a.lifetime is None else {"lifetime": a.lifetime}
    run(
        a.algo,
        preset=a.preset,
        budget=a.budget,
        num_envs=a.num_envs,
        n_steps=a.n_steps,
        seed=a.seed,
        test_episodes=a.test_episodes,
        **extra,
    )


if __name__ == "__main__":
    main()
