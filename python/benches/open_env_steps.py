"""Env-steps per second of cgrail/OpenEnded-v0's vector env (one thread), with zero commands.

    python python/benches/open_env_steps.py [--num-envs N] [--seconds S] [--reps K] [--change-map]

Each rep steps N worlds with zero commands (both arms still: every episode
runs to its 800-step limit and autoresets) for S seconds and prints the
env-steps per second (N x steps / wall time). The world is stepped on the
calling thread with the GIL released. The change map is off unless
``--change-map`` (its cost: ``change_map_steps.py``).
"""

import argparse
import time

import gymnasium as gym
import numpy as np

import cgrail  # noqa: F401  (registers the env)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--seconds", type=float, default=2.0)
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--change-map", action="store_true", help="the change map in the observation")
    a = p.parse_args()
    env = gym.make_vec("cgrail/OpenEnded-v0", num_envs=a.num_envs, change_map=a.change_map)
    env.reset(seed=0)
    actions = np.zeros((a.num_envs, 2, 4), np.float32)
    for _ in range(a.reps):
        steps, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < a.seconds:
            env.step(actions)
            steps += 1
        dt = time.perf_counter() - t0
        print(f"{a.num_envs} worlds: {a.num_envs * steps / dt / 1e6:.2f} M env-steps/s ({steps} steps in {dt:.2f} s)")


if __name__ == "__main__":
    main()
