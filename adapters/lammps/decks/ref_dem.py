#!/usr/bin/env python3
"""Independent re-implementation of LAMMPS 29Sep2021u2 pair granular / fix wall/gran granular
(hooke + linear_history + damping velocity|mass_velocity, optional limit_damping),
fix nve/sphere and fix move rotate, used to check LAMMPS dumps step-by-step.
Everything follows the source line-by-line (see NOTES.md)."""
import math, sys

# switches to test ALTERNATIVE (wrong) hypotheses; all False = LAMMPS behaviour
ALT={"fncrit_elastic":False, "pair_lever_full_radius":False, "hist_after_force":False, "reset_spring_only":False, "wall_lever_contact":False}

def sub(a,b): return [a[0]-b[0],a[1]-b[1],a[2]-b[2]]
def dot(a,b): return a[0]*b[0]+a[1]*b[1]+a[2]*b[2]
def cross(a,b): return [a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0]]

class Model:
    def __init__(s, kn, etan, kt, xgt, mu, damping='velocity', limit=False):
        s.kn,s.etan,s.kt,s.xgt,s.mu,s.damping,s.limit = kn,etan,kt,xgt,mu,damping,limit

def contact(m, n, delta, vr, wr, meff, hist, dt, histupdate):
    """n: unit normal pointing towards particle i; vr = v_i - v_j; wr = R_i w_i + R_j w_j
    (wall: R_i w_i). Returns (Fntot, fs vector); updates hist in place (pair_granular.cpp 349-533)."""
    Fne = m.kn*delta
    vnnr = dot(vr,n)
    dn = 1.0 if m.damping=='velocity' else meff
    dnp = m.etan*dn
    Fdamp = -dnp*vnnr
    Fntot = Fne + Fdamp
    if m.limit and Fntot < 0.0: Fntot = 0.0
    vt = [vr[k]-n[k]*vnnr for k in range(3)]
    vtr = [vt[0]-(n[2]*wr[1]-n[1]*wr[2]), vt[1]-(n[0]*wr[2]-n[2]*wr[0]), vt[2]-(n[1]*wr[0]-n[0]*wr[1])]
    Fscrit = m.mu*abs(Fne if ALT["fncrit_elastic"] else Fntot)
    kt = m.kt; dampt = m.xgt*dnp
    if histupdate and not ALT["hist_after_force"]:
        rsht = dot(hist,n)
        if abs(rsht)*kt > 1e-10*Fscrit:
            shrmag = math.sqrt(dot(hist,hist))
            for k in range(3): hist[k] -= rsht*n[k]
            prj = math.sqrt(dot(hist,hist))
            sc = shrmag/prj if prj > 0 else 0.0
            for k in range(3): hist[k] *= sc
        for k in range(3): hist[k] += vtr[k]*dt
    fs = [-kt*hist[k]-dampt*vtr[k] for k in range(3)]
    if histupdate and ALT["hist_after_force"]:
        for k in range(3): hist[k] += vtr[k]*dt
    fsm = math.sqrt(dot(fs,fs))
    if fsm > Fscrit:
        if math.sqrt(dot(hist,hist)) != 0.0:
            for k in range(3): hist[k] = -1.0/kt*(Fscrit*fs[k]/fsm + (0.0 if ALT["reset_spring_only"] else dampt*vtr[k]))
            fs = [f*Fscrit/fsm for f in fs]
        else:
            fs = [0.0,0.0,0.0]
    return Fntot, fs

class P:
    def __init__(s, x, v, w, r, m, integ='nve'):
        s.x,s.v,s.w,s.r,s.m,s.integ = list(x),list(v),list(w),r,m,integ
        s.f=[0.0]*3; s.t=[0.0]*3; s.x0=list(x)

def forces(parts, pairmodel, walls, dt, histupdate, hist, gravity=None):
    for p in parts: p.f=[0.0]*3; p.t=[0.0]*3
    N=len(parts)
    if pairmodel is not None:
        for i in range(N):
            for j in range(i+1,N):
                pi,pj = parts[i],parts[j]
                d = sub(pi.x,pj.x); rsq=dot(d,d); rs=pi.r+pj.r
                key=(i,j)
                if rsq >= rs*rs:
                    hist[key]=[0.0,0.0,0.0]; continue
                h = hist.setdefault(key,[0.0,0.0,0.0])
                r=math.sqrt(rsq); n=[d[k]/r for k in range(3)]
                delta=rs-r
                meff=pi.m*pj.m/(pi.m+pj.m)
                vr=sub(pi.v,pj.v); wr=[pi.r*pi.w[k]+pj.r*pj.w[k] for k in range(3)]
                Fn,fs = contact(pairmodel,n,delta,vr,wr,meff,h,dt,histupdate)
                F=[n[k]*Fn+fs[k] for k in range(3)]
                tor=[n[1]*fs[2]-n[2]*fs[1], n[2]*fs[0]-n[0]*fs[2], n[0]*fs[1]-n[1]*fs[0]]
                for k in range(3):
                    pi.f[k]+=F[k]; pj.f[k]-=F[k]
                    lev_i = pi.r if ALT["pair_lever_full_radius"] else pi.r-0.5*delta
                    lev_j = pj.r if ALT["pair_lever_full_radius"] else pj.r-0.5*delta
                    pi.t[k]-=lev_i*tor[k]; pj.t[k]-=lev_j*tor[k]
    for wi,(model,axis,lo,hi) in enumerate(walls):
        for i,p in enumerate(parts):
            dx=[0.0,0.0,0.0]
            del1=p.x[axis]-lo; del2=hi-p.x[axis]
            dx[axis] = del1 if del1<del2 else -del2
            rsq=dot(dx,dx); key=('w',wi,i)
            if rsq > p.r*p.r:
                hist[key]=[0.0,0.0,0.0]; continue
            h=hist.setdefault(key,[0.0,0.0,0.0])
            r=math.sqrt(rsq); n=[dx[k]/r for k in range(3)]; delta=p.r-r
            wr=[p.r*p.w[k] for k in range(3)]
            Fn,fs=contact(model,n,delta,list(p.v),wr,p.m,h,dt,histupdate)
            tor=[n[1]*fs[2]-n[2]*fs[1], n[2]*fs[0]-n[0]*fs[2], n[0]*fs[1]-n[1]*fs[0]]
            for k in range(3):
                p.f[k]+=n[k]*Fn+fs[k]; p.t[k]-=(p.r-0.5*delta if ALT["wall_lever_contact"] else p.r)*tor[k]
    if gravity is not None:
        for p in parts:
            for k in range(3): p.f[k]+=p.m*gravity[k]

def run(parts, pairmodel, walls, dt, nsteps, gravity=None, rot=None, out=None):
    """rot = (point, unit axis, period) for particles with integ=='move'"""
    hist={}
    forces(parts,pairmodel,walls,dt,False,hist,gravity)
    traj=[[ (list(p.x),list(p.v),list(p.w),list(p.f),list(p.t)) for p in parts]]
    dtf=0.5*dt
    for step in range(1,nsteps+1):
        for p in parts:
            if p.integ=='nve':
                for k in range(3):
                    p.v[k]+=dtf/p.m*p.f[k]
                for k in range(3):
                    p.x[k]+=dt*p.v[k]
                dti=(dtf/0.4)/(p.r*p.r*p.m)
                for k in range(3): p.w[k]+=dti*p.t[k]
            elif p.integ=='move':
                P0,R,T=rot; om=2*math.pi/T; arg=om*(step*dt)
                c_,s_=math.cos(arg),math.sin(arg)
                d=sub(p.x0,P0); dr=dot(d,R); c=[dr*R[k] for k in range(3)]
                a=[d[k]-c[k] for k in range(3)]; b=cross(R,a)
                disp=[a[k]*c_+b[k]*s_ for k in range(3)]
                p.x=[P0[k]+c[k]+disp[k] for k in range(3)]
                p.v=[om*q for q in cross(R,disp)]
                p.w=[om*R[k] for k in range(3)]
        forces(parts,pairmodel,walls,dt,True,hist,gravity)
        for p in parts:
            if p.integ=='nve':
                for k in range(3): p.v[k]+=dtf/p.m*p.f[k]
                dti=(dtf/0.4)/(p.r*p.r*p.m)
                for k in range(3): p.w[k]+=dti*p.t[k]
        traj.append([ (list(p.x),list(p.v),list(p.w),list(p.f),list(p.t)) for p in parts])
    return traj

def read_dump(fn):
    frames=[]; lines=open(fn).read().split('\n'); i=0
    while i < len(lines):
        if lines[i].startswith('ITEM: NUMBER OF ATOMS'):
            n=int(lines[i+1]); i+=2
        elif lines[i].startswith('ITEM: ATOMS'):
            rows=[list(map(float,lines[i+1+k].split())) for k in range(n)]
            frames.append(sorted(rows)); i+=1+n
        else: i+=1
    return frames

def compare(traj, frames, label):
    worst={}
    names=['x','v','w','f','t']
    for s,(fr_ref,fr_l) in enumerate(zip(traj,frames)):
        for a,(ref,row) in enumerate(zip(fr_ref,fr_l)):
            vals=row[1:]
            for q in range(5):
                for k in range(3):
                    r=ref[q][k]; l=vals[3*q+k]
                    err=abs(r-l)/(1.0+abs(r))
                    if err>worst.get(names[q],(0,))[0]: worst[names[q]]=(err,s,a+1,r,l)
    print(label, 'frames compared:', min(len(traj),len(frames)))
    for k in names:
        if k in worst: print('  max rel err %s: %.3e (step %d atom %d ref %.17g lmp %.17g)'%((k,)+worst[k]))
        else: print('  max rel err %s: 0'%k)
