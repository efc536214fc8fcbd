import json, subprocess, itertools
exec(open('docs/lab/screens/centre/gen.py').read().split('X=[')[0])
F=[0.015,0.015,0.004]; F2=[0.01,0.01,0.004]; X=[0.004,0.015,0.015]
vs=[]
for ly, lsz, lz, mid in itertools.product([0.02,0.025,0.03],['F','F2'],[-0.07,-0.06],['under','behind']):
    hs={'F':F,'F2':F2}
    m = ([0,0,-0.045],F) if mid=='under' else ([0.05,0,0.0],X)
    name=f"u_{ly}_{lsz}_{lz}_{mid}"
    cfg(name,[-0.02,ly,lz],m[0],[-0.02,-ly,lz],hs[lsz],m[1],hs[lsz]); vs.append(name)
def run(n):
    out = subprocess.run(['target/release/cgrail','probe','--config','/tmp/'+n+'.toml','--format','json'],capture_output=True,text=True).stdout
    d=json.loads(out); P=d['properties']; c=d['spheres'][1]; ex=d['exploration']
    p1=[(e['ends']['spheres'][1], sum(e['ends']['plates'][3:6])) for e in ex]
    e=c['early']; m=e['misses']
    return f"{n}: P1 {P['P1']['holds']} P2 {P['P2']['holds']} P3 {P['P3']['holds']} P4 {P['P4']['holds']} | b={[round(x,2) for x in c['b']]} B={c['one_reach']:.2f} thr {e['arm']} l{e['lambda']} succ {e['success']:.2f} own {[round(x,3) for x in m['own_plates']]} oth {m['other_plates']:.3f} share {m['other_plate_share']:.3f} miss-share={c['misses']['other_plate_share']:.3f} P1c={[(round(a,3),round(b,3)) for a,b in p1]}"
from concurrent.futures import ThreadPoolExecutor
with ThreadPoolExecutor(2) as ex:
    for r in ex.map(run, vs): print(r, flush=True)
