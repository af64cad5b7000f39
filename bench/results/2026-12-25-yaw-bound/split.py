# split.py RUN: time, distance, mean speed and yaw rate in new space (explored volume growing >= 1 m3 over that
# progress second) and in explored space, from RUN/progress.csv and RUN/trajectory.csv
import csv,sys,math
d=sys.argv[1]
P=list(csv.DictReader(open(d+'/progress.csv')))
T=list(csv.DictReader(open(d+'/trajectory.csv')))
grow={}
for a,b in zip(P,P[1:]):
    grow[int(float(a['t_s']))]=float(b['explored_volume_m3'])-float(a['explored_volume_m3'])
acc={'new':[0,0,0],'old':[0,0,0]}
prev=None
for r in T:
    t=float(r['t_s']); v=math.hypot(float(r['vx']),float(r['vy']),float(r['vz']))
    if prev is not None:
        dt=t-prev[0]; yr=abs((float(r['yaw'])-prev[1]+math.pi)%(2*math.pi)-math.pi)/dt if dt>0 else 0
        k='new' if grow.get(int(t),0)>=1 else 'old'
        acc[k][0]+=dt; acc[k][1]+=v*dt; acc[k][2]+=yr*dt
    prev=(t,float(r['yaw']))
for k,(t,dist,yaw) in acc.items(): print(f"{k}: {t:.1f} s, {dist:.1f} m, mean speed {dist/t:.2f} m/s, yaw {yaw:.1f} rad ({yaw/t:.2f} rad/s)")
