"""Env steps/s of ``signbot.gym.SignbotVectorEnv`` (H1, rapier) by number of environments.

``python python/bench/vec_env.py [--envs 1 2 4 8] [--steps 100]``

Each run: a vector environment of N worlds on SignBot's training setup (pushes,
randomization, observation noise) playing four random upper-body motions, reset with a seed,
then ``--steps`` steps of small random actions; prints N, steps, seconds and env steps/s
(N × steps / seconds). The worlds step in Rust on all cores (rayon), without the GIL.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from signbot.gym import SignbotVectorEnv


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--envs", type=int, nargs="+", default=[1, 2, 4, 8])
    p.add_argument("--steps", type=int, default=100)
    args = p.parse_args()
    rng = np.random.default_rng(0)
    for n in args.envs:
        env = SignbotVectorEnv(n, seed=1)
        env.reset(seed=1)
        actions = (rng.normal(size=(args.steps,) + env.action_space.shape) * 0.1).astype(np.float32)
        start = time.perf_counter()
        for k in range(args.steps):
            env.step(actions[k])
        seconds = time.perf_counter() - start
        print(f"num_envs {n}: {args.steps} steps in {seconds:.2f} s = {n * args.steps / seconds:.0f} env steps/s")


if __name__ == "__main__":
    main()
