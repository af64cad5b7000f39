import csv,sys,math
for f in sys.argv[1:]:
    rows=list(csv.DictReader(open(f)))
    n=len(rows); dt=float(rows[1]['t_s'])-float(rows[0]['t_s'])
    bins=[0]*5; yawsat=0; tot=0; dist=0
    for i,r in enumerate(rows):
        v=math.sqrt(sum(float(r[k])**2 for k in ('vx','vy','vz')))
        bins[min(4,int(v/0.5))]+=dt; tot+=dt; dist+=v*dt
        if i>0:
            dy=float(r['yaw'])-float(rows[i-1]['yaw']); dy=(dy+math.pi)%(2*math.pi)-math.pi
            if abs(dy)/dt>0.9: yawsat+=dt
    print(f, "T=%.1f dist=%.1f mean=%.2f"%(tot,dist,dist/tot), "speed bins 0-.5/.5-1/1-1.5/1.5-2/2+:", " ".join("%.0f%%"%(100*b/tot) for b in bins), "yaw>0.9: %.0f%%"%(100*yawsat/tot))
