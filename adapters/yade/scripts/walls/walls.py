# wetcell YADE research script, case 2: spheres from a file, fixed wall spheres (static and
# rigidly rotating about z), group masks, torque about z on each wall group.
# Run headless:  yade -n -x -j1 walls.py INFILE OUTPREFIX MASKS CS NSTEPS
#   INFILE   lines "id radius x y z vx vy vz group" (# comments); group 0 mobile,
#            1 static wall, 2 rotating wall
#   MASKS    on | off   (off = control run without the wall-wall exclusion)
#   CS       pair tangential damping gamma_t in kg/s (0 for the exact phys-based torque check)
#   NSTEPS   number of steps (output every 100)
# Writes OUTPREFIX.torque (one line per output step) and OUTPREFIX.summary.
# Exit 0 on success, 2 on bad arguments/input, 3 if a check fails.
import sys, os, math

def fail(code, msg):
    sys.stderr.write("walls.py: " + msg + "\n")
    sys.exit(code)

if len(sys.argv) != 6 or sys.argv[3] not in ("on", "off"):
    fail(2, "usage: walls.py INFILE OUTPREFIX on|off CS NSTEPS")
infile, prefix, masks, cs_pair, nsteps = sys.argv[1], sys.argv[2], sys.argv[3] == "on", float(sys.argv[4]), int(sys.argv[5])
every = 100

rho = 2000.0
k, kt, g0, mu = 120.0, 120.0, 0.5e-3, 0.5
dt = 1.35e-5
Omega = 2 * math.pi / 100.0

# Masks (Collider::mayCollide): a pair may interact if (maskA & maskB) != 0 and NOT
# (maskA == maskB and (maskA & collider.avoidSelfInteractionMask) != 0).
# All walls (static and rotating) share mask 6 = 2|4; mobile spheres have 3 = 1|2;
# avoidSelfInteractionMask = 4. wall-wall: equal masks with bit 4 -> excluded;
# mobile-wall: 3&6 = 2 -> interact; mobile-mobile: 3&4 = 0 -> not excluded.
MASK_MOBILE, MASK_WALL, AVOID = 3, 6, 4

mat = O.materials.append(ViscElMat(kn=2 * k, cn=2 * g0, ks=2 * kt, cs=2 * cs_pair,
                                   frictionAngle=math.atan(mu), density=rho))
groups = {0: [], 1: [], 2: []}
fileid = {}
try:
    for line in open(infile):
        line = line.split("#")[0].split()
        if not line:
            continue
        if len(line) != 9:
            fail(2, "bad line in %s: %r" % (infile, line))
        fid = int(line[0]); r = float(line[1])
        x, y, z, vx, vy, vz = map(float, line[2:8]); g = int(line[8])
        if g not in groups:
            fail(2, "bad group %d" % g)
        m_ = (MASK_MOBILE if g == 0 else MASK_WALL) if masks else 1
        b = O.bodies.append(sphere((x, y, z), r, material=mat, fixed=(g != 0), mask=m_))
        O.bodies[b].state.vel = Vector3(vx, vy, vz)
        groups[g].append(b); fileid[b] = fid
except (OSError, ValueError) as ex:
    fail(2, "cannot read %s: %s" % (infile, ex))
mob, stat, rot = groups[0], groups[1], groups[2]
x0 = {b: Vector3(O.bodies[b].state.pos) for b in rot}

collider = InsertionSortCollider([Bo1_Sphere_Aabb()], avoidSelfInteractionMask=(AVOID if masks else 0))
lines = []
def torques_pre():
    # called after InteractionLoop, before NewtonIntegrator: positions are those the forces
    # were computed at.
    tint = {1: 0.0, 2: 0.0, 0: 0.0}
    nww = 0
    for I in O.interactions:
        if not I.isReal:
            continue
        F2 = I.phys.normalForce + I.phys.shearForce          # force on id2 (id1 gets -F2)
        cp = I.geom.contactPoint
        tz = cp[0] * F2[1] - cp[1] * F2[0]
        g1 = grp[I.id1]; g2 = grp[I.id2]
        tint[g2] += tz
        tint[g1] -= tz
        if g1 != 0 and g2 != 0:
            nww += 1
    st = [sumTorques(l, (0, 0, 1), (0, 0, 0)) for l in (rot, stat, mob)]
    # rotation check: angle after this step's RotationEngine+Newton will be (iter+1)*Omega*dt
    cur.clear()
    cur.extend([O.iter, tint[2], tint[1], tint[0], st[0], st[1], st[2], nww, O.interactions.countReal()])
cur = []
maxrot = [0.0, 0.0]
def after_newton():
    n = O.iter + 1                      # steps completed once this step finishes
    a = n * Omega * dt
    ca, sa = math.cos(a), math.sin(a)
    for b in rot:
        p = O.bodies[b].state.pos; q = x0[b]
        ex = Vector3(ca * q[0] - sa * q[1], sa * q[0] + ca * q[1], q[2])
        maxrot[0] = max(maxrot[0], (p - ex).norm())
        v = O.bodies[b].state.vel
        vex = Vector3(-Omega * p[1], Omega * p[0], 0)
        maxrot[1] = max(maxrot[1], (v - vex).norm() / vex.norm())
    st_after = [sumTorques(l, (0, 0, 1), (0, 0, 0)) for l in (rot, stat)]
    lines.append(tuple(cur) + tuple(st_after))

grp = {}
for g, l in groups.items():
    for b in l:
        grp[b] = g

O.engines = [
    ForceResetter(),
    collider,
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                    [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                    [Law2_ScGeom_ViscElPhys_Basic()]),
    PyRunner(command="torques_pre()", iterPeriod=every, initRun=True),
    RotationEngine(ids=rot, rotationAxis=(0, 0, 1), angularVelocity=Omega,
                   rotateAroundZero=True, zeroPoint=(0, 0, 0)),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, -9.81)),
    PyRunner(command="after_newton()", iterPeriod=every, initRun=True),
]
O.dt = dt
O.run(nsteps, True)

# wall-wall interactions present at the end?
ww_final = sum(1 for I in O.interactions if I.isReal and grp[I.id1] != 0 and grp[I.id2] != 0)
hdr = ("# iter Trot_intr Tstat_intr Tmob_intr Trot_sumTorques Tstat_sumTorques Tmob_sumTorques "
       "n_wallwall n_real Trot_sumTorques_afterNewton Tstat_sumTorques_afterNewton\n"
       "# *_intr: sum over real interactions of (contactPoint x (normalForce+shearForce))_z on the group;\n"
       "# sumTorques(ids,(0,0,1),(0,0,0)); both read between InteractionLoop and NewtonIntegrator;\n"
       "# the last two columns are read after NewtonIntegrator (positions already moved)\n")
tmp = prefix + ".torque.tmp"
with open(tmp, "w") as f:
    f.write(hdr)
    for l in lines:
        f.write("%d %.17g %.17g %.17g %.17g %.17g %.17g %d %d %.17g %.17g\n" % l)
os.rename(tmp, prefix + ".torque")

d_rot = max(abs(l[1] - l[4]) for l in lines)
d_stat = max(abs(l[2] - l[5]) for l in lines)
d_sum = max(abs(l[4] + l[5] + l[6]) for l in lines)
d_after_rot = max(abs(l[9] - l[4]) for l in lines)
scale = max(max(abs(l[4]), abs(l[5])) for l in lines)
out = ["masks = %s" % masks, "cs_pair = %.17g" % cs_pair, "nsteps = %d" % nsteps, "dt = %.17g" % dt,
       "bodies = %d (mobile %d, static %d, rotating %d)" % (len(O.bodies), len(mob), len(stat), len(rot)),
       "max_wallwall_interactions_at_output = %d" % max(l[7] for l in lines),
       "wallwall_interactions_final = %d" % ww_final,
       "max_abs_torque = %.6e" % scale,
       "max |Trot_intr - Trot_sumTorques| = %.6e" % d_rot,
       "max |Tstat_intr - Tstat_sumTorques| = %.6e" % d_stat,
       "max |Trot + Tstat + Tmob| (sumTorques) = %.6e" % d_sum,
       "max |Trot_sumTorques(after Newton) - Trot_sumTorques(before)| = %.6e" % d_after_rot,
       "max rotating-wall position error vs R(n Omega dt) x0 = %.6e m" % maxrot[0],
       "max rotating-wall rel. velocity error vs Omega x r = %.6e" % maxrot[1],
       "mobile z final = %s" % " ".join("%.6e" % O.bodies[b].state.pos[2] for b in mob),
       "static walls moved = %.3e m" % max((O.bodies[b].state.pos - O.bodies[b].state.refPos).norm() for b in stat)]
txt = "\n".join(out) + "\n"
tmp = prefix + ".summary.tmp"
with open(tmp, "w") as f:
    f.write(txt)
os.rename(tmp, prefix + ".summary")
sys.stdout.write(txt)
if masks and (ww_final or max(l[7] for l in lines)):
    fail(3, "wall-wall interactions despite masks")
