# Draws docs/lab/frontier-NAME.png from docs/lab/screens/frontier-NAME.json
# (pip install matplotlib; python3 docs/lab/screens/frontier-plot.py [NAME], NAME
# "middle-plate" (the w0-close family, the default) or "default-middle-plate").
import json, os, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

here = os.path.dirname(os.path.abspath(__file__))
name = sys.argv[1] if len(sys.argv) > 1 else "middle-plate"
rows = json.load(open(os.path.join(here, f"frontier-{name}.json")))
h = [r["h"] * 200 for r in rows]  # plate side, cm
fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
a.plot(h, [r["bandit_20k"] for r in rows], "o-", label="Bandit at 20k (claim 3 needs < 0.7)")
a.plot(h, [r["cgrail_10k"] for r in rows], "s-", label="C-GRAIL at 10k (claim 1 needs >= 0.9)")
a.plot(h, [r["cgrail_20k"] for r in rows], "s--", label="C-GRAIL at 20k")
a.axhline(0.9, color="grey", lw=0.8, ls=":")
a.axhline(0.7, color="grey", lw=0.8, ls=":")
a.set_xlabel("middle plate side (cm)")
a.set_ylabel("performance, mean of goals and seeds 0..4")
a.set_ylim(-0.02, 1.05)
a.legend(fontsize=8, loc="lower left")
a.set_title("Learning: no plate size serves both claims")
side = [sum(x for x in (r["ratio"][0], r["ratio"][2])) / 2 for r in rows]
b.plot(h, side, "o-", color="C3", label="exploration sphere : own plates (side spheres)")
b.axhline(1.0, color="C3", lw=0.8, ls=":")
b.set_xlabel("middle plate side (cm)")
b.set_ylabel("ratio")
b2 = b.twinx()
b2.plot(h, [r["c"] for r in rows], "^-", color="C4", label="blocking fraction c (mean of spheres)")
b2.set_ylabel("c")
b2.set_ylim(0, 1.05)
lines = b.get_legend_handles_labels()
lines2 = b2.get_legend_handles_labels()
b.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=8, loc="upper right")
b.set_title("The probe: blocking costs exploration")
fig.tight_layout()
fig.savefig(os.path.join(os.path.dirname(here), f"frontier-{name}.png"), dpi=90)
