import json, subprocess, itertools, sys
exec(open('docs/lab/screens/centre/gen.py').read().split('X=[')[0])
X=[0.004,0.015,0.015]; F=[0.015,0.015,0.004]
X2=[0.004,0.01,0.01]; F2=[0.01,0.01,0.004]
variants = {}
for (lz, ly, lsz, mpos, msz) in itertools.product([-0.06,-0.07],[0.035,0.04],['X','X2'],[(-0.04,0,-0.06),(-0.04,0,-0.07),(-0.05,0,-0.06)],['X2','F2']):
    name = f"v_l{lz}_{ly}_{lsz}_m{mpos[0]}_{mpos[2]}_{msz}"
    hs = {'X':X,'X2':X2,'F2':F2}
    cfg(name, [-0.03,ly,lz], list(mpos), [-0.03,-ly,lz], hs[lsz], hs[msz], hs[lsz])
    variants[name]=1
def run(n):
    out = subprocess.run(['target/release/cgrail','probe','--config','/tmp/'+n+'.toml','--format','json'],capture_output=True,text=True).stdout
    d=json.loads(out); P=d['properties']; c=d['spheres'][1]
    ex=d['exploration']
    p1=[(e['ends']['spheres'][1], sum(e['ends']['plates'][3:6])) for e in ex]
    return f"{n}: P1 {P['P1']['holds']} P2 {P['P2']['holds']} P3 {P['P3']['holds']} P4 {P['P4']['holds']} | centre b={[round(x,2) for x in c['b']]} B={c['one_reach']:.3f} thr-share={c['early']['misses']['other_plate_share']:.3f} miss-share={c['misses']['other_plate_share']:.3f} P1c={[(round(a,3),round(b,3)) for a,b in p1]}"
from concurrent.futures import ThreadPoolExecutor
with ThreadPoolExecutor(2) as ex:
    for r in ex.map(run, sorted(variants)): print(r, flush=True)
