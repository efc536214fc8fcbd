#!/usr/bin/env python3
"""What a competence predictor that generalises over the context bits would
have predicted, given the outcomes a C-Transfer run actually had.

    cgrail export RUN.mcap --format csv -o RUN.csv
    python3 docs/lab/screens/c-transfer/predictor.py RUN.csv [RUN.csv ...]

Per goal (the `sphere` column), two predictors over x = [1, the 9 presence
bits of the trial's context], trained on every attempt of the goal toward
its 0/1 outcome at the agent's competence rate 0.1: normalised LMS on a
linear output (with no bit set it is exactly cgrail's per-context EMA) and
logistic regression. Beside them, cgrail's per-goal-context EMA. Printed
every 2,000 trials up to 10,000, then every 10,000, per goal: (goal, highest
linear prediction over the goal's contexts, how many are >= 0.7, highest
logistic prediction, how many >= 0.7, highest EMA, the linear bias weight).
First order only: the run's behaviour is taken as it was, so this measures
whether such a predictor would have named any teacher at all.
"""
import csv, sys, math
def bits(c): return [1.0]+[float((c>>i)&1) for i in range(9)]
for path in sys.argv[1:]:
    W={}  # goal -> weights (NLMS linear)
    L={}  # goal -> weights (logistic, lr 0.1)
    ema={}
    seen={}
    first={'nlms':None,'logit':None,'ema':None}
    marks={}
    with open(path) as f:
        r=csv.DictReader(f)
        for row in r:
            if row['goal']=='': continue
            t=int(row['trial']); g=int(row['sphere']); c=int(row['context'])
            s=1.0 if row['success']=='true' else 0.0
            x=bits(c)
            w=W.setdefault(g,[0.0]*10)
            p=sum(a*b for a,b in zip(w,x)); n=sum(v*v for v in x)
            for i in range(10): w[i]+=0.1*(s-p)*x[i]/n
            lw=L.setdefault(g,[0.0]*10)
            z=sum(a*b for a,b in zip(lw,x)); q=1/(1+math.exp(-z))
            for i in range(10): lw[i]+=0.1*(s-q)*x[i]
            e=ema.get((g,c),0.0); e+=0.1*(s-e); ema[(g,c)]=e
            seen.setdefault(g,set()).add(c)
            if t%2000==0 or t==49999:
                row_=[t]
                for g2 in sorted(W):
                    preds=[sum(a*b for a,b in zip(W[g2],bits(cc))) for cc in seen[g2]]
                    lp=[1/(1+math.exp(-sum(a*b for a,b in zip(L[g2],bits(cc))))) for cc in seen[g2]]
                    ep=[ema.get((g2,cc),0) for cc in seen[g2]]
                    row_.append((g2, round(max(preds),2), sum(p>=0.7 for p in preds), round(max(lp),2), sum(p>=0.7 for p in lp), round(max(ep),2), round(W[g2][0],2)))
                marks[t]=row_
    print(path)
    for t in sorted(marks):
        if t%10000==0 or t==49999 or t<=10000: print(marks[t])
