import sys, math
import os; sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ref_dem import *
rho1=1.909859317102744; rho2=2.5
m1=rho1*4.0/3.0*math.pi*0.5**3; m2=rho2*4.0/3.0*math.pi*0.3**3
which=sys.argv[1]
if which=='pair':
    parts=[P([0,0,0],[1.0,0.3,0.0],[0,0,5.0],0.5,m1), P([0.78,0.2,0.03],[-0.5,0,0.1],[1.0,-2.0,0.0],0.3,m2)]
    mdl=Model(1e5,20.0,5e4,0.5,0.3)
    traj=run(parts,mdl,[],1e-5,1500)
    compare(traj, read_dump('dyn_pair.dump'), 'pair dyn vs LAMMPS')
    # show whether the contact slid
elif which=='wall':
    parts=[P([0,0,0.52],[2.0,0.0,-1.0],[0,0,0],0.5,m1)]
    mdl=Model(1e5,50.0,5e4,0.5,0.2)
    traj=run(parts,None,[(mdl,2,0.0,1e20)],1e-5,3000,gravity=[0,0,-9.81])
    compare(traj, read_dump('dyn_wall.dump'), 'wall dyn vs LAMMPS')
elif which=='move':
    parts=[P([1.0,0,0],[0,0,0],[0,0,0],0.5,m1,'move'), P([1.0,0.95,0.0],[0,0,0],[0,0,0],0.5,m1,'nve')]
    mdl=Model(1e5,20.0,5e4,0.5,0.3)
    traj=run(parts,mdl,[],1e-5,2000,rot=([0,0,0],[0,0,1.0],0.5))
    compare(traj, read_dump('dyn_move.dump'), 'fix move rotate + contact vs LAMMPS')
if len(sys.argv)>2:
    import ref_dem
    for key in ref_dem.ALT:
        for k2 in ref_dem.ALT: ref_dem.ALT[k2]=False
        ref_dem.ALT[key]=True
        print('--- alternative hypothesis:',key)
        sys.argv=[sys.argv[0],which]
        exec(open(__file__).read().split('if len(sys.argv)>2')[0])
