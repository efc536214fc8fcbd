"""What recording costs: cgrail/OpenEnded-v0's step with and without cgrail.RecordTrials, and the bytes per trial.

    python python/benches/record_steps.py [--episodes N] [--reps K] [--raw]
    python python/benches/record_steps.py --num-envs 64 [--steps S] [--reps K]

Each rep runs the same N episodes (seed 0, random commands drawn
beforehand, one per step, a declared goal in every other episode, so the
agent costs nothing) on the env as ``gym.make`` gives it, then the same
episodes through ``cgrail.RecordTrials`` to a file (commands kept, zstd
chunks, the summary at close); the two alternate so that load from elsewhere
hits both, and the fastest rep of each is compared. ``--raw`` times the
unwrapped env (no Gymnasium wrappers), where the recording's share is
largest. Target: recording costs at most 20% of the env's step
time. Prints each rep, then the overhead and the file's bytes per trial
and per step. With ``--num-envs N`` it times the vector env (next-step
autoreset, one thread) for ``--steps`` steps of N worlds, bare and through
``cgrail.RecordTrials`` (one file per world), the same way.
"""

import argparse
import os
import tempfile
import time

import gymnasium as gym
import numpy as np

import cgrail

# Random commands, drawn beforehand (incompressible, as a learner's continuous actions are).
TABLE = np.random.default_rng(0).uniform(-1, 1, (100_000, 2, 4)).astype(np.float32)


def episodes(env, n):
    """Run n episodes; returns the steps taken."""
    steps = 0
    env.reset(seed=0)
    for e in range(n):
        if e:
            env.reset(options={"goal": (e // 2) % 3 if e % 2 else None})
        for k in range(800):
            _, _, term, trunc, _ = env.step(TABLE[(e * 800 + k) % len(TABLE)])
            if term or trunc:
                break
        steps += k + 1
    return steps


def vector(n, steps, reps):
    """The vector env of n worlds, bare and recorded (one file per world)."""
    d = tempfile.mkdtemp()
    # Random commands for every world and step, drawn beforehand (none repeats).
    acts = np.random.default_rng(0).uniform(-1, 1, (steps, n, 2, 4)).astype(np.float32)
    best_bare = best_rec = float("inf")
    for rep in range(reps):
        times = []
        for recorded in (False, True):
            env = gym.make_vec("cgrail/OpenEnded-v0", num_envs=n, change_map=False)
            if recorded:
                env = cgrail.RecordTrials(env, os.path.join(d, "w-{i}.mcap"), system="bench", force=True)
            env.reset(seed=0)
            t = time.perf_counter()
            for k in range(steps):
                env.step(acts[k % len(acts)])
            env.close()
            times.append(time.perf_counter() - t)
        best_bare, best_rec = min(best_bare, times[0]), min(best_rec, times[1])
        print(f"rep {rep}: bare {times[0]:.3f} s, recorded {times[1]:.3f} s ({100 * (times[1] / times[0] - 1):+.1f}%)")
    size = sum(os.path.getsize(os.path.join(d, f"w-{i}.mcap")) for i in range(n))
    print(
        f"{n} worlds x {steps} steps: bare {n * steps / best_bare / 1e6:.2f} M env-steps/s, recorded "
        f"{n * steps / best_rec / 1e6:.2f} M; overhead {100 * (best_rec / best_bare - 1):+.1f}% (fastest of {reps}); "
        f"{size} bytes in {n} files, {size / (n * steps):.2f} bytes/step"
    )


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--raw", action="store_true", help="time the unwrapped env (no Gymnasium wrappers)")
    p.add_argument("--num-envs", type=int, default=1, help="time the vector env of this many worlds")
    p.add_argument("--steps", type=int, default=4000, help="vector env: steps of every world")
    a = p.parse_args()
    if a.num_envs > 1:
        return vector(a.num_envs, a.steps, a.reps)
    path = os.path.join(tempfile.mkdtemp(), "bench.mcap")
    best_bare = best_rec = float("inf")
    for rep in range(a.reps):
        env = gym.make("cgrail/OpenEnded-v0")
        env = env.unwrapped if a.raw else env
        t = time.perf_counter()
        steps = episodes(env, a.episodes)
        bare = time.perf_counter() - t
        env = gym.make("cgrail/OpenEnded-v0")
        env = env.unwrapped if a.raw else env
        t = time.perf_counter()
        with cgrail.RecordTrials(env, path, system="bench", force=True) as rec:
            steps2 = episodes(rec, a.episodes)
        recorded = time.perf_counter() - t
        assert steps == steps2
        best_bare, best_rec = min(best_bare, bare), min(best_rec, recorded)
        print(f"rep {rep}: bare {bare:.3f} s, recorded {recorded:.3f} s ({100 * (recorded / bare - 1):+.1f}%)")
    size = os.path.getsize(path)
    print(
        f"{a.episodes} episodes, {steps} steps{' (unwrapped)' if a.raw else ''}: bare {1e6 * best_bare / steps:.2f} us/step, "
        f"recorded {1e6 * best_rec / steps:.2f} us/step; overhead {100 * (best_rec / best_bare - 1):+.1f}% "
        f"(fastest of {a.reps}); {size} bytes, {size / a.episodes:.0f} bytes/trial, {size / steps:.2f} bytes/step"
    )


if __name__ == "__main__":
    main()
