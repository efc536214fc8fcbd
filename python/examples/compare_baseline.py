"""The worked example of docs/agents.md: an agent of your own beside C-GRAIL, on the paper's metrics.

    python python/examples/compare_baseline.py --trials 3000 --dir baseline-vs-c-grail

Runs ``competence_baseline.py``'s agent in cgrail/OpenEnded-v0 for
``--trials`` trials (recorded with cgrail.RecordTrials), replays the
recording (every trial re-simulated and verified), records C-GRAIL for the
same trials and seed, and puts both on the paper's metrics:

- the online performance of each goal (Section IV-B: success over the last
  30 attempts per local context, mean over contexts) at the end, and the
  trials until it first reached 0.5 and 0.9 (``cgrail summarize``);
- the success of the final policy over all 512 contexts (``cgrail.evaluate``
  for the baseline, ``cgrail eval`` of C-GRAIL's final state, both
  ``cgrail-eval/1`` documents, 2 episodes per goal and context, C-GRAIL
  with its exploration noise off as the baseline's is).

Writes, in ``--dir``: the two recordings, ``table.md`` (the table),
``curves.svg`` (the learning curves of both, side by side, as
``cgrail summarize --plot`` draws them) and the two eval documents; prints
the table.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import cgrail

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import competence_baseline  # noqa: E402

NAMES = ("left", "centre", "right")


def cli(*args: str) -> None:
    """The cgrail command compiled into the package, in a child process."""
    subprocess.run([sys.executable, "-m", "cgrail._cli", *args], check=True)


def table(summary: dict, evals: dict) -> str:
    rows = [
        "| system | goal | online performance at the end | trials to 0.5 | trials to 0.9 | success over 512 contexts |",
        "|---|---|---|---|---|---|",
    ]
    for run in summary["runs"]:
        ev = {g["name"]: g["success_all"] for g in evals[run["system"]]["evaluations"][-1]["goals"]}
        for g in run["goals"]:
            never = lambda x: "never" if x is None else f"{x:,}"  # noqa: E731
            rows.append(
                f"| {run['system']} | {g['name']} | {g['final_performance']:.3f} | {never(g['trials_to_0_5'])} "
                f"| {never(g['trials_to_0_9'])} | {ev.get(g['name'], float('nan')):.3f} |"
            )
    return "\n".join(rows) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--trials", type=int, default=3000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--dir", default="baseline-vs-c-grail")
    p.add_argument("--episodes", type=int, default=2, help="evaluation episodes per goal and context")
    a = p.parse_args(argv)
    d = Path(a.dir)
    d.mkdir(parents=True, exist_ok=True)
    mine, theirs = d / "competence-baseline.mcap", d / "c-grail.mcap"

    agent = competence_baseline.run(a.trials, a.seed, str(mine))
    rep = cgrail.replay(mine)
    if rep["status"] != "verified":
        raise SystemExit(f"{mine} does not replay: {rep['status']}")
    print(f"{mine}: {a.trials} trials recorded, replay {rep['status']} ({rep['checked']} trials re-simulated)")
    evals = {"competence-baseline": cgrail.evaluate(agent.policy, a.episodes, name="competence-baseline", trials=a.trials)}

    cgrail.run(system="c-grail", seed=a.seed, trials=a.trials, out=theirs, force=True, progress=False)
    evals["c-grail"] = cgrail.eval(theirs, episodes=a.episodes, noise="none")
    for name, doc in evals.items():
        (d / f"{name}-eval.json").write_text(json.dumps(doc, indent=2) + "\n")

    summary = cgrail.summarize([mine, theirs])
    text = table(summary, evals)
    (d / "table.md").write_text(text)
    cli("summarize", str(mine), str(theirs), "--plot", str(d / "curves.svg"), "--force")
    print(text, end="")
    print(f"wrote {d / 'table.md'} and {d / 'curves.svg'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
