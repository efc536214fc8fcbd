"""Plot a C-GRAIL recording's learning curve with polars and matplotlib.

    python python/examples/plot_learning_curve.py [RECORDING.mcap] [-o curve.png]

Reads the recording with ``cgrail.read`` into a polars DataFrame (one row
per trial) and plots the paper's performance per goal (``perf_left``,
``perf_centre``, ``perf_right``: success over the last 30 attempts at the
goal in each context, averaged over contexts, as in Fig. 3) against the
trial, and when each goal was discovered. Without a
recording it first records one: 10,000 trials of C-GRAIL, seed 0, to
``runs/c-grail-seed0-10k.mcap`` (a few seconds). Needs polars, pyarrow is
not needed, and matplotlib.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # write files, open no window
import matplotlib.pyplot as plt  # noqa: E402
import polars as pl  # noqa: E402

import cgrail  # noqa: E402

GOALS = {"left": "#E69F00", "centre": "#56B4E9", "right": "#009E73"}  # Okabe-Ito, as cgrail's plots


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("recording", nargs="?", type=Path)
    p.add_argument("-o", "--out", type=Path, help="the PNG (default: next to the recording)")
    args = p.parse_args()
    path = args.recording
    if path is None:
        path = Path("runs/c-grail-seed0-10k.mcap")
        if not path.exists():
            cgrail.run(system="c-grail", seed=0, trials=10_000, out=path)
    df = pl.DataFrame(cgrail.read(path))
    meta = cgrail.summarize([path])["runs"][0]
    found = df.filter(pl.col("discovered_sphere").is_not_null()).select("trial", "discovered_sphere")

    found_at = {list(GOALS)[sphere]: trial for trial, sphere in found.iter_rows()}

    fig, ax = plt.subplots(figsize=(8, 4.2), dpi=120)
    for goal, colour in GOALS.items():
        when = f" (found at trial {found_at[goal]:,})" if goal in found_at else " (never found)"
        ax.plot(df["trial"], df[f"perf_{goal}"], color=colour, lw=1.6, label=goal + when)
    ax.axhline(0.9, color="0.7", lw=0.8, ls="--")
    ax.set_xlabel("trial")
    ax.set_ylabel("performance (success, last 30 per context)")
    ax.set_ylim(0, 1.02)
    ax.set_xlim(0, df["trial"].max())
    ax.legend(title="goal", loc="lower right", frameon=False)
    ax.set_title(f"{meta['system']}, seed {meta['seed']}: {len(df):,} trials ({path.name})", fontsize=10)
    fig.tight_layout()
    out = args.out or path.with_suffix(".png")
    fig.savefig(out)
    print(f"wrote {out}: {len(df):,} trials; final performance "
          + ", ".join(f"{g} {df[f'perf_{g}'][-1]:.2f}" for g in GOALS))


if __name__ == "__main__":
    main()
