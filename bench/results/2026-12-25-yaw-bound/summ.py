# summ.py DIR: medians of DIR/<scene>-s<seed>/report.json against main FAEP rows (office, outdoor s1-3; file scenes once)
import json,sys,os,statistics
base={'office':[180.8,213.6,200.0],'outdoor':[190.0,185.1,183.0],'complex_office':[266.6],'pillar':[201.6],'duplex_office':[276.9]}
d=sys.argv[1]; tot_b=tot_n=0; rows=[]
for sc,b in base.items():
    ts=[];cols=0;term=[]
    for s in range(1,len(b)+1):
        f=f'{d}/{sc}-s{s}/report.json'
        if not os.path.exists(f): ts.append(None); continue
        r=json.load(open(f)); ts.append(r['exploration_time_s']); cols+=r['collisions']; term.append(r['termination'][:6]+' %.3f'%r['coverage_ratio'])
    got=[t for t in ts if t is not None]
    if len(got)==len(b):
        mb=statistics.median(b); mn=statistics.median(got); tot_b+=mb; tot_n+=mn
        rows.append(f"{sc:15s} base {mb:6.1f} new {mn:6.1f} ratio {mn/mb:.3f}  runs {' '.join('%.1f'%t for t in got)} coll {cols} {term}")
    else: rows.append(f"{sc:15s} incomplete {ts}")
print(os.path.basename(d)); print("\n".join(rows))
if tot_b: print(f"sum of medians base {tot_b:.1f} new {tot_n:.1f} ratio {tot_n/tot_b:.3f}")
