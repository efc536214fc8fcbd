"""A random agent in cgrail/Reach-v0: what random actions touch.

    python python/examples/random_agent.py [--episodes 300] [--goal left] [--arm left] [--seed 0]

Two kinds of random actions, each for ``--episodes`` episodes on the single
env: uniform in [-1, 1] at every step, and the exploration of an untrained
expert of the paper (Appendix, Eq. 14-15): its command 0.5 plus noise that
is an exponential moving average (factor 0.08) of Gaussian draws of sd 2,
which wanders far enough to touch things. Each prints how its episodes
ended. Then the noisy agent again on the vector env (64 worlds per call),
timed.
"""

import argparse
import collections
import time

import gymnasium as gym
import numpy as np

import cgrail  # noqa: F401  (registers cgrail/Reach-v0)


class PaperNoise:
    """An untrained expert's exploration: ``a = clip(2 n, -1, 1)``, ``n += 0.08 (2 z - n)``."""

    def __init__(self, rng, shape=(4,)):
        self.rng, self.shape = rng, shape
        self.n = np.zeros(shape)

    def reset(self, mask=None):
        if mask is None:
            self.n[...] = 0.0
        else:
            self.n[mask] = 0.0

    def __call__(self):
        self.n += 0.08 * (2.0 * self.rng.standard_normal(self.shape) - self.n)
        return np.clip(2.0 * self.n, -1.0, 1.0).astype(np.float32)


def ending(info, reward):
    if info["sphere"] >= 0:
        return "the pursued sphere" if reward > 0 else "another sphere"
    return "an obstacle" if info["obstacle"] >= 0 else "nothing (step limit)"


def run(env, act, reset, episodes, seed):
    counts = collections.Counter()
    obs, info = env.reset(seed=seed)
    for _ in range(episodes):
        reset()
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(act())
            done = terminated or truncated
        counts[ending(info, reward)] += 1
        obs, info = env.reset()
    return counts


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--goal", default="left")
    p.add_argument("--arm", default="left")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    rng = np.random.default_rng(args.seed)
    env = gym.make("cgrail/Reach-v0", goal=args.goal, arm=args.arm)

    noise = PaperNoise(rng)
    agents = {
        "uniform": (lambda: rng.uniform(-1, 1, 4).astype(np.float32), lambda: None),
        "paper's exploration noise": (noise, noise.reset),
    }
    for name, (act, reset) in agents.items():
        start = time.perf_counter()
        counts = run(env, act, reset, args.episodes, args.seed)
        print(f"{name}: {args.episodes} episodes of goal {args.goal!r} with the {args.arm} arm "
              f"({time.perf_counter() - start:.1f} s) touched")
        for what, k in counts.most_common():
            print(f"  {what:22s} {k:5d} ({k / args.episodes:.0%})")

    # The noisy agent on the vector env: 64 worlds per call, episodes restart by themselves
    # (next-step autoreset), so the noise of a world is reset when its episode ends.
    n = 64
    envs = gym.make_vec("cgrail/Reach-v0", num_envs=n, vectorization_mode="vector_entry_point", goal=args.goal, arm=args.arm)
    noise = PaperNoise(rng, (n, 4))
    envs.reset(seed=args.seed)
    ended, steps, start = 0, 0, time.perf_counter()
    while ended < args.episodes:
        obs, reward, terminated, truncated, info = envs.step(noise())
        done = terminated | truncated
        noise.reset(done)
        ended += int(done.sum())
        steps += n
    elapsed = time.perf_counter() - start
    print(f"vector env ({n} worlds): {ended} episodes, {steps:,} env-steps in {elapsed:.2f} s "
          f"({steps / elapsed:,.0f} env-steps/s with the noise made in numpy)")


if __name__ == "__main__":
    main()
