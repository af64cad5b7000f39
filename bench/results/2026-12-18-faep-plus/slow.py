import csv,sys,math
f=sys.argv[1]
rows=list(csv.DictReader(open(f)))
dt=float(rows[1]['t_s'])-float(rows[0]['t_s'])
both=slow_yaw=slow_noyaw=0; acc_dec=0
prev_v=0
for i,r in enumerate(rows[1:],1):
    v=math.sqrt(sum(float(r[k])**2 for k in ('vx','vy','vz')))
    dy=float(r['yaw'])-float(rows[i-1]['yaw']); dy=(dy+math.pi)%(2*math.pi)-math.pi
    yr=abs(dy)/dt
    if v<1.0:
        if yr>0.6: slow_yaw+=dt
        else: slow_noyaw+=dt
    prev_v=v
print("slow(<1m/s) with yaw>0.6: %.1f s, slow without yaw: %.1f s"%(slow_yaw,slow_noyaw))
