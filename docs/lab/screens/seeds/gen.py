#!/usr/bin/env python3
"""Write a world TOML (NAME.toml in the current folder) from the default world
with overrides: gen.py NAME key=JSON ...; keys side_off, side_he (the left
sphere's plates [left, middle, right]; the right sphere's mirror them),
centre_off, centre_he, centres, radius, extra (raw TOML lines)."""
import sys, json
D = dict(
 side_off=[[0.05,0.05,0.05],[0.0,0.0,-0.045],[0.05,-0.05,0.05]],
 side_he=[[0.015,0.004,0.015],[0.015,0.015,0.004],[0.015,0.004,0.015]],
 centre_off=[[0.01,0.04,0.07],[0,0,-0.045],[0.01,-0.04,0.07]],
 centre_he=[[0.01,0.01,0.004],[0.015,0.015,0.004],[0.01,0.01,0.004]],
 centres=[[0.25,0.1,0.06],[0.35,0.0,0.08],[0.25,-0.1,0.06]],
 radius=0.03, extra="")
name = sys.argv[1]
for kv in sys.argv[2:]:
    k, v = kv.split("=", 1)
    D[k] = v if k == "extra" else json.loads(v)
def mirror(off):  # the right sphere's plates mirror the left's (left<->right swap, y negated)
    l, m, r = off
    return [[r[0], -r[1], r[2]], [m[0], -m[1], m[2]], [l[0], -l[1], l[2]]]
def mirror_he(he):
    l, m, r = he
    return [r, m, l]
offs = [D["side_off"], D["centre_off"], mirror(D["side_off"])]
hes = [D["side_he"], D["centre_he"], mirror_he(D["side_he"])]
with open(f"{name}.toml", "w") as f:
    f.write("[world]\n")
    f.write(f"sphere_radius = {D['radius']}\n")
    f.write(f"sphere_centres = {json.dumps(D['centres'])}\n")
    f.write(f"sphere_obstacle_offsets = {json.dumps(offs)}\n")
    f.write(f"sphere_obstacle_half_extents = {json.dumps(hes)}\n")
    f.write(D["extra"].replace("\\n", "\n") + "\n")
print(f"{name}.toml")
