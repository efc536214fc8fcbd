#!/usr/bin/env python3
"""Per goal sphere over trials 8,000-10,000 of `cgrail export --format csv`
files: how many trials, which arm served it, success and time-out shares,
and the mean noise sd; then the performance at the last trial.
Usage: python3 arms.py run1.csv [run2.csv ...]"""
import csv, collections, sys
for p in sys.argv[1:]:
    rows=list(csv.DictReader(open(p)))
    out=[p.split('/')[-1]]
    for s in '012':
        R=[r for r in rows[8000:] if r['sphere']==s]
        a=collections.Counter(r['arm'] for r in R)
        ok=sum(r['success']=='true' for r in R)
        to=sum(r['outcome']=='timeout' for r in R)
        out.append(f"s{s}: n{len(R)} arms L{a.get('0',0)}/R{a.get('1',0)} succ {ok/max(1,len(R)):.2f} to {to/max(1,len(R)):.2f} sd {sum(float(r['noise_sd']) for r in R)/max(1,len(R)):.2f}")
    out.append("perf %s/%s/%s"%tuple(f"{float(rows[-1][k]):.2f}" for k in ['perf_left','perf_centre','perf_right']))
    print(' | '.join(out))
