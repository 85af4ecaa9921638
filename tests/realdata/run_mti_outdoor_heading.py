#!/usr/bin/env python3
"""mti_g710_foot's straight outdoor walks and runs: the heading change of the insole track from its
first 10 m to its last 10 m against the GNSS path's (the course from the fixes, fixType 3, hAcc
< 20 m, moving > 0.5 m/s), pure ZUPT with no added bias and with +0.1 deg/s on the body z gyro from
t = 3 s on (after the start's alignment, which would otherwise learn it). Prints a markdown table
(docs/results.md#heading-consistency). Usage: run_mti_outdoor_heading.py [INSOLE] [DATASETS]"""
import csv, math, sys, subprocess, os, tempfile
import numpy as np
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
B = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, 'build/host/bin/insole')
D = os.path.join(sys.argv[2] if len(sys.argv) > 2 else os.environ.get('INSOLE_DATASETS', os.path.join(ROOT, '../shared/datasets')), 'mti_g710_foot')
os.chdir(tempfile.mkdtemp(prefix='mti_outdoor_'))
walks=['foot_walk_outdoor/2022_1_12_straight_walk_70_foot1','foot_walk_outdoor/2022_1_12_straight_walk_foot2',
       'foot_run_outdoor/2022_1_12_straight_run_50_foot1','foot_run_outdoor/2022_1_12_straight_run_foot2']
def seg_course(e, n, first):
    # course of the first / last 10 m of the path (by distance along it)
    d=np.concatenate([[0],np.cumsum(np.hypot(np.diff(e),np.diff(n)))])
    L=d[-1]
    if first: m=d<=min(10.0,L/3)
    else: m=d>=L-min(10.0,L/3)
    i=np.where(m)[0]; return math.degrees(math.atan2(e[i[-1]]-e[i[0]], n[i[-1]]-n[i[0]])), L
w=lambda a:(a+180)%360-180
print('| walk | GNSS path (m) | GNSS course change, first to last 10 m (deg) | pure ZUPT heading error at the end, no bias / +0.1 deg/s (deg) |')
print('|---|---|---|---|')
for wk in walks:
    stem=os.path.basename(wk)
    g=list(csv.DictReader(open(D+'/'+wk+'_gnss.csv')))
    g=[r for r in g if int(r['fixType'])>=3 and float(r['hAcc_m'])<20]
    lat=np.array([float(r['lat_deg']) for r in g]); lon=np.array([float(r['lon_deg']) for r in g]); sp=np.array([float(r['gSpeed_mps']) for r in g])
    mv=np.where(sp>0.5)[0]; lat=lat[mv[0]:mv[-1]+1]; lon=lon[mv[0]:mv[-1]+1]
    n=(lat-lat[0])*111320.0; e=(lon-lon[0])*111320.0*math.cos(math.radians(lat[0]))
    c0,L=seg_course(e,n,True); c1,_=seg_course(e,n,False)
    errs=[]
    for bias in (0.0, 0.1):
        src=D+'/'+wk+'_imu.csv'; tmp='b_%s_%g.csv'%(stem,bias)
        with open(src) as fi, open(tmp,'w',newline='') as fo:
            r=csv.DictReader(fi); wr=csv.DictWriter(fo, r.fieldnames); wr.writeheader()
            for row in r:
                # +bias about body z (down) = -sensor z (the descriptor's axis map)
                row['gz_rps']=repr(float(row['gz_rps'])-(math.radians(bias) if float(row['t_s'])>=3.0 else 0.0)); wr.writerow(row)
        subprocess.run([os.path.join(ROOT, 'tools/import'),'-q','--dataset','mti_g710_foot',tmp,'-o',tmp+'.lcm'],check=True)
        subprocess.run([B,'replay',tmp+'.lcm','-o',tmp+'.traj.csv','--method','zupt'],check=True,stderr=subprocess.DEVNULL)
        t=np.genfromtxt(tmp+'.traj.csv',delimiter=',',names=True)
        s0,_=seg_course(t['y'],t['x'],True); s1,_=seg_course(t['y'],t['x'],False)
        errs.append(w((s1-s0)-(c1-c0)))
        for f in (tmp,tmp+'.lcm',tmp+'.traj.csv'): os.remove(f)
    print('| %s | %.1f | %+.1f | %+.1f / %+.1f |'%(stem,L,w(c1-c0),errs[0],errs[1]))
