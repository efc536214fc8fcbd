#!/usr/bin/env python3
"""Teacher availability in C-Transfer runs, from `cgrail export FILE --format jsonl`.

    python3 docs/lab/screens/c-transfer/teachers.py RUN.jsonl [RUN.jsonl ...]

Per run: the first trial at which a goal-context's competence chi (its
`posterior` after an attempt) reaches the transfer threshold 0.7, and in
which context; how many goal-contexts are at 0.7 or more every 10,000
trials; teacher trials and copies per 10,000 trials; how many new contexts
were initialised from another (Algorithm 1, l. 17-19); and how many
obstacles the teaching contexts had.
"""
import json
import sys
from collections import Counter

THRESHOLD = 0.7
BLOCK = 10_000


def study(path):
    chi = {}
    first = None
    above = []
    teach = Counter()
    copies = Counter()
    inits = 0
    teacher_obstacles = Counter()
    trials = 0
    with open(path) as f:
        for line in f:
            r = json.loads(line)
            t = r["trial"]
            trials = t + 1
            for n in r["new_contexts"]:
                if n.get("initialised_from") is not None:
                    inits += 1
            g = r["goal"]
            if g is not None:
                ctx = r["goal_contexts"][g]
                chi[(g, ctx)] = r["posterior"]
                if first is None and r["posterior"] >= THRESHOLD:
                    first = (t, g, ctx)
            tr = r["transfer"]
            if tr is not None:
                teach[t // BLOCK] += 1
                copies[t // BLOCK] += tr["copied"]
                teacher_obstacles[bin(tr["teacher_context"]).count("1")] += 1
            if (t + 1) % BLOCK == 0:
                above.append(sum(v >= THRESHOLD for v in chi.values()))
    blocks = range((trials + BLOCK - 1) // BLOCK)
    print(path)
    if first:
        print(f"  first goal-context at chi >= {THRESHOLD}: trial {first[0]:,} (goal {first[1]}, context {first[2]}, {bin(first[2]).count('1')} obstacles)")
    else:
        print(f"  no goal-context reached chi >= {THRESHOLD}")
    print("  goal-contexts at chi >= 0.7 every 10k:", " / ".join(str(a) for a in above))
    print("  teacher trials per 10k:", " / ".join(str(teach[b]) for b in blocks),
          f"(total {sum(teach.values())}, copied {sum(copies.values())})")
    print("  new contexts initialised from another:", inits)
    tot = sum(teacher_obstacles.values())
    if tot:
        print("  teaching contexts by obstacle count:",
              ", ".join(f"{k}: {v / tot:.2f}" for k, v in sorted(teacher_obstacles.items())))


for p in sys.argv[1:]:
    study(p)
