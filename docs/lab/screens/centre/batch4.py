import json, subprocess
F=[0.015,0.015,0.004]; F2=[0.01,0.01,0.004]; Y=[0.015,0.004,0.015]
side_off=[[0.05,0.05,0.05],[0.0,0.0,-0.045],[0.05,-0.05,0.05]]; side_h=[Y,F,Y]
def cfg(name, centre, cl, cr, hc=F2):
    offs=[side_off,[cl,[0,0,-0.045],cr],side_off]; hs=[side_h,[hc,F,hc],side_h]
    open('/tmp/'+name+'.toml','w').write(f"""[agent]
scd_expert_level = 0.2
[world]
sphere_centres = [[0.25, 0.1, 0.06], {centre}, [0.25, -0.1, 0.06]]
sphere_obstacle_offsets = {offs}
sphere_obstacle_half_extents = {hs}
""")
vs=[]
for c in [[0.36,0,0.09],[0.34,0,0.08],[0.33,0,0.07],[0.34,0,0.07],[0.35,0,0.08]]:
    n=f"c_{c[0]}_{c[2]}"; cfg(n,c,[0.01,0.04,0.07],[0.01,-0.04,0.07]); vs.append(n)
def run(n):
    out = subprocess.run(['target/release/cgrail','probe','--config','/tmp/'+n+'.toml','--format','json'],capture_output=True,text=True).stdout
    d=json.loads(out); P=d['properties']; c=d['spheres'][1]; ex=d['exploration']
    p1=[(round(e['ends']['spheres'][1],3), round(sum(e['ends']['plates'][3:6]),3), round(sum(e['ends']['plates']),3), round(sum(e['ends']['spheres']),3)) for e in ex]
    e=c['early']; m=e['misses']
    shares=[round(s['early']['misses']['other_plate_share'],3) for s in d['spheres']]
    return f"{n}: P1 {P['P1']['holds']} P2 {P['P2']['holds']} P3 {P['P3']['holds']} P4 {P['P4']['holds']} | B={c['one_reach']:.2f} thr {e['arm']} l{e['lambda']} succ {e['success']:.2f} own {[round(x,3) for x in m['own_plates']]} oth {m['other_plates']:.3f} thr-shares {shares} P1c(centre,own,allplates,allspheres)={p1}"
from concurrent.futures import ThreadPoolExecutor
with ThreadPoolExecutor(1) as ex:
    for r in ex.map(run, vs): print(r, flush=True)
