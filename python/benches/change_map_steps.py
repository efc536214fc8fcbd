"""What the change map in the observation costs the vector envs: env-steps/s with it off and on.

    python python/benches/change_map_steps.py [--env reach,open] [--num-envs 256] [--seconds 2] [--reps 5] [--cpu 0]

For each env (``cgrail/Reach-v0``, ``cgrail/OpenEnded-v0``) builds the
native vector env of ``--num-envs`` worlds with ``change_map=False`` and
with ``change_map=True`` and steps each with random actions in [-1, 1]
(made before the clock starts; episodes autoreset as they end), ``--reps``
times in turn (off, on, off, on, ...), so each pair sees about the same
load. Prints every rep's env-steps per second (an env-step is one world's
step) and, per env, the median of each and the median of the pairs'
ratios (off / on: how many times slower the change map makes the step;
on a machine that other jobs share it is steadier than the ratio of the
medians). Pinned to ``--cpu`` (``-1``: not pinned), one thread.
"""

import argparse
import os
import statistics
import time

import gymnasium as gym
import numpy as np

import cgrail  # noqa: F401  (registers the envs)

IDS = {"reach": ("cgrail/Reach-v0", (4,)), "open": ("cgrail/OpenEnded-v0", (2, 4))}


def rate(env, batches, n, seconds):
    """Env-steps per second of ``env.step`` over ``batches``, after a warm-up."""
    for b in batches[:20]:
        env.step(b)
    calls, start = 0, time.perf_counter()
    while True:
        for b in batches:
            env.step(b)
        calls += len(batches)
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return calls * n / elapsed


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--env", default="reach,open", help="reach, open or both (comma-separated)")
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--seconds", type=float, default=2.0)
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--cpu", type=int, default=0, help="the core to pin to (-1: do not pin)")
    args = p.parse_args()
    if args.cpu >= 0 and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.cpu})
    n = args.num_envs
    rng = np.random.default_rng(0)
    print(f"{n} worlds, one thread, cpu {args.cpu}, load average {os.getloadavg()[0]:.1f}")
    for name in args.env.split(","):
        env_id, shape = IDS[name]
        batches = list(rng.uniform(-1, 1, size=(64, n) + shape).astype(np.float32))
        envs = {}
        for on in (False, True):
            envs[on] = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", change_map=on)
            envs[on].reset(seed=0)
        rates = {False: [], True: []}
        for _ in range(args.reps):
            for on in (False, True):
                r = rate(envs[on], batches, n, args.seconds)
                rates[on].append(r)
                print(f"  {env_id:20s} change_map={str(on):5s} {r:>12,.0f} env-steps/s")
        off, on = statistics.median(rates[False]), statistics.median(rates[True])
        ratio = statistics.median(a / b for a, b in zip(rates[False], rates[True]))
        print(f"{env_id}: median {off:,.0f} off, {on:,.0f} on: the change map costs {ratio:.2f}x (median of {args.reps} pairs)")


if __name__ == "__main__":
    main()
