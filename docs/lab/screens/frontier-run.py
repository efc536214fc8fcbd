# The frontier of claim 3 (docs/lab/reproduction.md, "The frontier of claim 3"), on one of two families:
# python3 docs/lab/screens/frontier-run.py 0.015,0.02,0.025,0.03,0.035,0.045,0.055,0.07
#   the w0-close family (ungated detector, side plates out of reach);
#   result docs/lab/screens/frontier-middle-plate.json;
# python3 docs/lab/screens/frontier-run.py default 0.015,0.02,0.025,0.03,0.035,0.045
#   the default world (gated detector, all nine plates near);
#   result docs/lab/screens/frontier-default-middle-plate.json.
# (After cargo build --release --examples; about 1-2 min per point on 2 cores.)
# Each point: every sphere's middle plate square with half-size h; cgrail probe, then Bandit
# and C-GRAIL, seeds 0..4, 20,000 trials; one JSON row per point on stdout.
import json, subprocess, os, sys
default = sys.argv[1] == "default"
tmp = "/tmp/cgrail-frontier" + ("-default" if default else "")
os.makedirs(tmp, exist_ok=True)
root=os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
hs=[float(x) for x in sys.argv[2 if default else 1].split(",")]
rows=[]
for h in hs:
    name=f"m{int(round(h*1000)):03d}"
    if default:
        side=f"[[0.015, 0.004, 0.015], [{h}, {h}, 0.004], [0.015, 0.004, 0.015]]"
        centre=f"[[0.01, 0.01, 0.004], [{h}, {h}, 0.004], [0.01, 0.01, 0.004]]"
        cfg=f"[world]\nsphere_obstacle_half_extents = [{side}, {centre}, {side}]\n"
    else:
        cfg=f"""[agent]
scd_expert_level = 0.0

[world]
sphere_centres = [[0.25, 0.1, 0.06], [0.36, 0.0, 0.09], [0.25, -0.1, 0.06]]
obstacle_offsets = [[0.0, 0.0, 1.0], [0.0, 0.0, -0.045], [0.0, 0.3, 1.0]]
obstacle_half_extents = [[0.015, 0.004, 0.015], [{h}, {h}, 0.004], [0.015, 0.004, 0.015]]
"""
    path=f"{tmp}/{name}.toml"; open(path,'w').write(cfg)
    pj=json.loads(subprocess.run([root+'/target/release/cgrail','probe','--config',path,'--format','json'],capture_output=True,text=True,check=True).stdout)
    out=f"{tmp}/out-{name}"
    subprocess.run([root+'/target/release/examples/claims','--config',path,'--seeds','0..5','--trials','20000','--threads','2','--systems','bandit,c-grail','--out',out],capture_output=True,text=True,check=True)
    def perf(system, trial):
        vals=[]
        for s in range(5):
            j=json.load(open(f"{out}/{system}-seed{s}.json"))
            idx=min(trial//j['every'], len(j['curve'])-1)
            vals.append(sum(j['curve'][idx])/3)
        return sum(vals)/len(vals)
    cg_ctx=[json.load(open(f"{out}/c-grail-seed{s}.json"))['contexts_total'] for s in range(5)]
    # blocking fraction: the no-plate best reach's success with only the middle plate present
    cs=[]; ratios=[]
    for s in pj['spheres']:
        r=s['best'][0]['success']; cs.append(1-r[2]/r[0] if r[0]>0 else 0)
        e=[x for x in pj['exploration'] if x['arm']==s['exploring_arm']][0]['ends']
        own=sum(e['plates'][3*s['sphere']+k] for k in range(3))
        ratios.append(e['spheres'][s['sphere']]/own if own>0 else float('inf'))
    row=dict(h=h, c=sum(cs)/3, c_per=cs, ratio=ratios, B=[s['one_reach'] for s in pj['spheres']],
             bandit_20k=perf('bandit',20000), cgrail_10k=perf('c-grail',10000), cgrail_20k=perf('c-grail',20000), cgrail_ctx=sum(cg_ctx)/5,
             P={p:pj['properties'][p]['holds'] for p in ['P1','P2','P3','P4']})
    rows.append(row); print(json.dumps(row), flush=True)
json.dump(rows, open(f"{tmp}/rows-" + sys.argv[-1].replace(",","_") + ".json","w"), indent=1)
