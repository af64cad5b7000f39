import csv,math,sys
for f in sys.argv[1:]:
    rows=list(csv.DictReader(open(f)))
    V=[(float(r['vx']),float(r['vy']),float(r['vz'])) for r in rows]
    sp=[math.sqrt(sum(c*c for c in v)) for v in V]
    n=len(sp); dips=0; rev=0; i=30
    while i<n-30:
        if sp[i]<0.5 and sp[i]<=min(sp[i-5:i+6]):
            a=V[i-30]; b=V[i+30]
            na=math.sqrt(sum(c*c for c in a)); nb=math.sqrt(sum(c*c for c in b))
            cosang=sum(x*y for x,y in zip(a,b))/(na*nb) if na>0.1 and nb>0.1 else 1
            dips+=1; rev+= cosang< -0.3
            i+=30
        else: i+=1
    print(f, "dips<0.5:",dips,"reversals(angle>107deg over +-1s):",rev, "T=%.0f"%(n/30))
