"""A simple learner on one goal: the cross-entropy method over constant commands.

    python python/examples/cem_reach.py [--goal centre] [--arm right] [--context none] [--generations 15] [--seed 0]

The paper's experts end up close to a constant command driven straight
through joint space (a saturated reach); this learner searches that
family directly. Each generation samples 64 commands (4 numbers in
[-1, 1]) from a Gaussian, plays each for one episode in 4 worlds of the
vector env (256 worlds, one Rust call per step), scores a command by its
mean reward (+1 the pursued sphere, 0 another sphere, -1 an obstacle, -0.5
the step limit), and refits the Gaussian to the best 8. With ``--context
none`` every episode draws a new context, so a command must avoid every
plate of the goal's sphere in every context; with an int it is learned
for that one context. Prints each generation's success, then the best
command's success over 1,024 new episodes.
"""

import argparse

import gymnasium as gym
import numpy as np

import cgrail  # noqa: F401  (registers cgrail/Reach-v0)

POPULATION, EPISODES, ELITE = 64, 4, 8


def episode_rewards(envs, commands, noise_sd, rng):
    """The reward at the end of each world's first episode, each world driving its constant command."""
    n = envs.num_envs
    envs.reset()
    final = np.full(n, np.nan)
    while np.isnan(final).any():
        a = commands + noise_sd * rng.standard_normal(commands.shape)
        _, reward, terminated, truncated, _ = envs.step(np.clip(a, -1, 1).astype(np.float32))
        first = (terminated | truncated) & np.isnan(final)
        final[first] = reward[first]
    return final


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--goal", default="centre")
    p.add_argument("--arm", default="right")
    p.add_argument("--context", default="none", help='"none" (drawn every episode) or 0..511')
    p.add_argument("--generations", type=int, default=15)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    context = None if args.context == "none" else int(args.context, 0)
    rng = np.random.default_rng(args.seed)
    envs = gym.make_vec(
        "cgrail/Reach-v0",
        num_envs=POPULATION * EPISODES,
        vectorization_mode="vector_entry_point",
        goal=args.goal,
        arm=args.arm,
        context=context,
    )
    envs.reset(seed=args.seed)
    mean, sd = np.zeros(4), np.full(4, 0.7)
    for g in range(args.generations):
        pop = np.clip(mean + sd * rng.standard_normal((POPULATION, 4)), -1, 1)
        rewards = episode_rewards(envs, np.repeat(pop, EPISODES, axis=0), 0.05, rng)
        score = rewards.reshape(POPULATION, EPISODES).mean(axis=1)
        elite = pop[np.argsort(-score)[:ELITE]]
        mean, sd = elite.mean(axis=0), elite.std(axis=0) + 0.02
        print(f"generation {g:2d}: success {np.mean(rewards == 1.0):5.1%}, obstacles {np.mean(rewards == -1.0):5.1%}, "
              f"best score {score.max():+.2f}, command {np.array2string(mean, precision=2)}")
    rewards = np.concatenate([episode_rewards(envs, np.tile(mean, (envs.num_envs, 1)), 0.0, rng) for _ in range(4)])
    print(f"the learned command {np.array2string(mean, precision=3)}: success {np.mean(rewards == 1.0):.1%} "
          f"over {len(rewards)} new episodes (obstacle {np.mean(rewards == -1.0):.1%}, "
          f"other sphere {np.mean(rewards == 0.0):.1%}, step limit {np.mean(rewards == -0.5):.1%})")


if __name__ == "__main__":
    main()
