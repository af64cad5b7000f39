# yawwork.py RUN...: total yaw turned, time with |yaw rate| > 0.1, and the rate/acceleration-limited
# lower bound of the yaw work (each monotonic turn of amplitude A at 1 rad/s, 1.571 rad/s^2 from rest to rest)
import csv,sys,math
W,AL=1.0,1.571
def tmin(A): return A/W+W/AL if A>W*W/AL else 2*math.sqrt(A/AL)
for d in sys.argv[1:]:
    T=list(csv.DictReader(open(d+'/trajectory.csv')))
    ys=[float(r['yaw']) for r in T]; ts=[float(r['t_s']) for r in T]
    dy=[(b-a+math.pi)%(2*math.pi)-math.pi for a,b in zip(ys,ys[1:])]
    total=sum(abs(x) for x in dy); busy=sum(ts[i+1]-ts[i] for i,x in enumerate(dy) if abs(x)/(ts[i+1]-ts[i])>0.1)
    turns=[];acc=0;sgn=0
    for x in dy:
        s=1 if x>1e-6 else (-1 if x<-1e-6 else 0)
        if s==0: continue
        if s!=sgn and acc>0: turns.append(acc); acc=0
        sgn=s; acc+=abs(x)
    if acc>0: turns.append(acc)
    big=[a for a in turns if a>0.05]
    lb=sum(tmin(a) for a in big)
    print(f"{d}: T {ts[-1]:.1f} s, yaw {total:.1f} rad, busy {busy:.1f} s ({busy/ts[-1]*100:.0f} %), {len(big)} turns > 0.05 rad, their rest-to-rest bound {lb:.1f} s ({lb/ts[-1]*100:.0f} %)")
