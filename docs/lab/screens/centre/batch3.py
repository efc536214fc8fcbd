import json, subprocess, itertools, sys
exec(open('docs/lab/screens/centre/gen.py').read().split('X=[')[0])
F=[0.015,0.015,0.004]; F2=[0.01,0.01,0.004]; Y=[0.015,0.004,0.015]; Y2=[0.01,0.004,0.01]
vs=[]
for name,l,h in [("t1",[0.01,0.05,0.07],F2),("t2",[0.0,0.03,0.07],Y),("t3",[0.01,0.03,0.07],F),("t4",[0.0,0.03,0.07],Y2),("t5",[0.01,0.04,0.07],F2),("t6",[0.0,0.03,0.06],Y)]:
    cfg(name,l,[0,0,-0.045],[l[0],-l[1],l[2]],h,F,h); vs.append(name)
def run(n):
    out = subprocess.run(['target/release/cgrail','probe','--config','/tmp/'+n+'.toml','--format','json'],capture_output=True,text=True).stdout
    d=json.loads(out); P=d['properties']; c=d['spheres'][1]; ex=d['exploration']
    p1=[(e['ends']['spheres'][1], sum(e['ends']['plates'][3:6])) for e in ex]
    e=c['early']; m=e['misses']
    shares=[round(s['early']['misses']['other_plate_share'],3) for s in d['spheres']]
    ms=[round(s['misses']['other_plate_share'],3) for s in d['spheres']]
    return f"{n}: P1 {P['P1']['holds']} P2 {P['P2']['holds']} P3 {P['P3']['holds']} P4 {P['P4']['holds']} | b={[round(x,2) for x in c['b']]} B={c['one_reach']:.2f} thr {e['arm']} l{e['lambda']} succ {e['success']:.2f} own {[round(x,3) for x in m['own_plates']]} oth {m['other_plates']:.3f} thr-shares {shares} miss-shares {ms} P1c={[(round(a,3),round(b,3)) for a,b in p1]}"
from concurrent.futures import ThreadPoolExecutor
with ThreadPoolExecutor(1) as ex:
    for r in ex.map(run, vs): print(r, flush=True)
