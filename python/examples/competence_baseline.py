"""A simple open-ended learner of your own in cgrail's experiment (numpy only).

    python python/examples/competence_baseline.py --trials 3000 --out baseline.mcap --eval baseline-eval.json

The agent is deliberately simple, so that its numbers are easy to read
beside C-GRAIL's (docs/agents.md shows them side by side):

- **Skills**: a reach is one arm moving in a straight line in joint space,
  a constant command ``d`` (4 numbers in [-1, 1]) held until something is
  touched or the step limit. For each goal (sphere) and each local context
  of it (its three plates present or not: 8 contexts, as cgrail's metric
  groups them) the agent keeps the arm and direction that last touched it.
- **Discovery** (hindsight): whatever sphere a reach touches, that reach
  becomes the skill for that sphere in that context, whatever goal the
  episode pursued. A goal is "discovered" when its sphere is first touched;
  until then the agent declares no goal (free exploration, uncounted).
- **Goal selection by competence progress**: per goal, the success of its
  last 20 attempts; progress is the absolute difference between the mean
  of the last 10 and of the 10 before. The next goal is drawn with
  probability proportional to progress + 0.05 (among discovered goals;
  with probability 0.1, or while none is discovered, it explores freely).
- **Exploitation with noise**: pursuing goal g in local context c, it
  reuses the skill for (g, c), else the skill of g in the nearest context
  (Hamming distance), else a random reach; Gaussian noise on the direction
  shrinks with the skill's successes. A failure that touched nothing keeps
  the skill; a touch of another sphere teaches that sphere.

The run is recorded with ``cgrail.RecordTrials`` (each episode one trial,
the agent's choice as its own field), so ``cgrail replay``, ``summarize``,
``diff`` and ``export`` work on it, and the learned policy is evaluated
on the paper's ground truth with ``cgrail.evaluate``.
"""

from __future__ import annotations

import argparse
import json
import sys

import gymnasium as gym
import numpy as np

import cgrail

SPHERES = 3
LOCAL = 8


def local_context(obstacles: np.ndarray, sphere: int) -> int:
    """The 3 plate bits next to ``sphere`` (obstacles 3 s .. 3 s + 2), as cgrail's metric groups contexts."""
    b = obstacles[3 * sphere : 3 * sphere + 3]
    return int(b[0]) | int(b[1]) << 1 | int(b[2]) << 2


class CompetenceBaseline:
    """The agent of the module doc: skills per (goal, local context), chosen by competence progress."""

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        # skill[g][c]: (arm, direction (4,), successes) or None
        self.skill: list[list] = [[None] * LOCAL for _ in range(SPHERES)]
        self.history: list[list[bool]] = [[] for _ in range(SPHERES)]
        self.discovered = [False] * SPHERES

    # -- the goal ------------------------------------------------------
    def choose_goal(self) -> int | None:
        known = [g for g in range(SPHERES) if self.discovered[g]]
        if not known or self.rng.random() < 0.1:
            return None
        progress = []
        for g in known:
            h = self.history[g][-20:]
            recent, older = h[-10:], h[:-10]
            lp = abs(np.mean(recent) - np.mean(older)) if recent and older else 1.0
            progress.append(lp + 0.05)
        p = np.array(progress) / sum(progress)
        return int(known[self.rng.choice(len(known), p=p)])

    # -- the reach -----------------------------------------------------
    def reach(self, goal: int | None, obstacles: np.ndarray) -> tuple[int, np.ndarray]:
        """The arm and the constant command (4,) of this episode."""
        if goal is not None:
            c = local_context(obstacles, goal)
            s = self.skill[goal][c]
            if s is None:
                near = [(bin(c ^ k).count("1"), k) for k in range(LOCAL) if self.skill[goal][k] is not None]
                if near:
                    s = self.skill[goal][min(near)[1]]
            if s is not None:
                arm, d, wins = s
                sd = 0.3 / (1.0 + wins)
                return arm, np.clip(d + self.rng.normal(0.0, sd, 4), -1.0, 1.0)
        return int(self.rng.integers(2)), self.rng.uniform(-1.0, 1.0, 4)

    def learn(self, goal: int | None, obstacles: np.ndarray, arm: int, d: np.ndarray, sphere: int) -> None:
        """After an episode that touched ``sphere`` (-1: no sphere) pursuing ``goal``."""
        if goal is not None:
            self.history[goal].append(sphere == goal)
        if sphere >= 0:
            self.discovered[sphere] = True
            c = local_context(obstacles, sphere)
            old = self.skill[sphere][c]
            wins = old[2] + 1 if old is not None and sphere == goal else 1
            self.skill[sphere][c] = (arm, d.copy(), wins)

    # -- as a batched policy, for cgrail.evaluate ------------------------
    def policy(self, obs: dict) -> np.ndarray:
        """Greedy commands (no noise) for a batch of episodes with declared goals."""
        n = len(obs["goal"])
        out = np.zeros((n, 2, 4))
        for i in range(n):
            g = int(obs["goal"][i])
            c = local_context(obs["obstacles"][i], g)
            s = self.skill[g][c]
            if s is None:
                near = [(bin(c ^ k).count("1"), k) for k in range(LOCAL) if self.skill[g][k] is not None]
                s = self.skill[g][min(near)[1]] if near else None
            if s is not None:
                out[i, s[0]] = s[1]
        return out


def run(trials: int, seed: int, out: str | None, force: bool = True) -> CompetenceBaseline:
    """``trials`` episodes of the agent in cgrail/OpenEnded-v0 (contexts from ``seed``), recorded to ``out``."""
    agent = CompetenceBaseline(seed)
    env = gym.make("cgrail/OpenEnded-v0")
    if out is not None:
        env = cgrail.RecordTrials(env, out, system="competence-baseline", force=force)
    try:
        obs, info = env.reset(seed=seed)
        for t in range(trials):
            goal = agent.choose_goal()
            if t > 0 or goal is not None:
                obs, info = env.reset(options={"goal": goal})
            arm, d = agent.reach(goal, obs["obstacles"])
            action = np.zeros((2, 4), dtype=np.float32)
            action[arm] = d
            if out is not None:
                env.set_fields(json.dumps({"arm": arm, "direction": [round(float(x), 6) for x in d]}).encode())
            while True:
                obs, reward, terminated, truncated, info = env.step(action)
                if terminated or truncated:
                    break
            agent.learn(goal, obs["obstacles"], arm, action[arm].astype(np.float64), info["sphere"])
    finally:
        env.close()
    return agent


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--trials", type=int, default=3000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="baseline.mcap", help="the recording (cgrail replay / summarize read it)")
    p.add_argument("--eval", default=None, help="write cgrail.evaluate's document (cgrail eval's format) here")
    p.add_argument("--episodes", type=int, default=2, help="evaluation episodes per goal and context")
    args = p.parse_args(argv)
    agent = run(args.trials, args.seed, args.out)
    print(f"recorded {args.trials} trials to {args.out}; discovered {agent.discovered}")
    if args.eval:
        doc = cgrail.evaluate(agent.policy, args.episodes, name="competence-baseline", trials=args.trials)
        with open(args.eval, "w") as f:
            json.dump(doc, f, indent=2)
        perf = [round(g["success_all"], 3) for g in doc["evaluations"][0]["goals"]]
        print(f"evaluated over 512 contexts x 3 goals x {args.episodes}: success L/C/R {perf}; wrote {args.eval}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
