# wetcell YADE research script, case 1: head-on impact, linear spring-dashpot (ViscElMat).
# Run headless:  yade -n -x -j1 impact.py MODE DIVISOR OUTFILE
#   MODE    pair  : two free spheres, +/-0.05 m/s (relative speed 0.1 m/s)
#           fixed : sphere at 0.1 m/s hitting a sphere with dynamic=False
#   DIVISOR dt = t_c / DIVISOR (t_c of the unclipped analytic solution for that MODE)
#   OUTFILE results (key = value lines); OUTFILE.traj gets the per-step trajectory
# Exit code 0 on success; 2 on bad arguments; 3 if the measured values are implausible.
import sys, os, math

def fail(code, msg):
    sys.stderr.write("impact.py: " + msg + "\n")
    sys.exit(code)

if len(sys.argv) != 4 or sys.argv[1] not in ("pair", "fixed"):
    fail(2, "usage: impact.py pair|fixed DIVISOR OUTFILE")
mode = sys.argv[1]
divisor = float(sys.argv[2])
outfile = sys.argv[3]

# --- parameters (SI) ---
d = 2.2e-3; r = d / 2; rho = 2000.0
k = 120.0          # pair normal stiffness
g0 = 0.5e-3        # pair normal damping (kg/s)
vrel = 0.1
gap0 = 2e-6        # initial surface gap
m = 4.0 / 3.0 * math.pi * r**3 * rho
meff = m / 2 if mode == "pair" else m
w = math.sqrt(k / meff - (g0 / (2 * meff))**2)
tc = math.pi / w
e_an = math.exp(-g0 / (2 * meff) * tc)
dt = tc / divisor

# --- scene ---
# ViscElMat parameters of ONE material; two equal materials combine in series
# (1/(1/a+1/b)), so each gets twice the pair value. All four of kn, cn, ks, cs are set:
# a NaN kn would silently be replaced by 2*young*R.
mat = O.materials.append(ViscElMat(kn=2 * k, cn=2 * g0, ks=0.0, cs=0.0,
                                   frictionAngle=0.0, density=rho, label="grain"))
if mode == "pair":
    x1, x2 = -(r + gap0 / 2), (r + gap0 / 2)
    v1, v2 = vrel / 2, -vrel / 2
    b1 = O.bodies.append(sphere((x1, 0, 0), r, material=mat))
    b2 = O.bodies.append(sphere((x2, 0, 0), r, material=mat))
else:
    x1, x2 = -(d + gap0), 0.0
    v1, v2 = vrel, 0.0
    b1 = O.bodies.append(sphere((x1, 0, 0), r, material=mat))
    b2 = O.bodies.append(sphere((x2, 0, 0), r, material=mat, fixed=True))  # dynamic=False
O.bodies[b1].state.vel = Vector3(v1, 0, 0)
O.bodies[b2].state.vel = Vector3(v2, 0, 0)

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                    [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                    [Law2_ScGeom_ViscElPhys_Basic()]),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),   # default damping is 0.2!
]
O.dt = dt

# --- run, record after every O.step() ---
# After O.step(): O.iter = n, pos = x(n dt), vel = v((n - 1/2) dt) (leapfrog mid-step),
# O.forces = forces evaluated in that step (at x((n-1) dt)).
rows = []
phys_seen = [float("nan")] * 4
def rec():
    if phys_seen[0] != phys_seen[0]:
        for I in O.interactions:
            if I.isReal:
                phys_seen[:] = [I.phys.kn, I.phys.cn, I.phys.ks, I.phys.cs]
    p1 = O.bodies[b1].state.pos[0]; p2 = O.bodies[b2].state.pos[0]
    u1 = O.bodies[b1].state.vel[0]; u2 = O.bodies[b2].state.vel[0]
    f1 = O.forces.f(b1)[0]
    rows.append((O.iter, O.time, p1, p2, u1, u2, f1, O.interactions.countReal()))
rec()
t_needed = gap0 / vrel + tc
nsteps = int(math.ceil(1.2 * t_needed / dt)) + 5
for i in range(nsteps):
    O.step()
    rec()

# trajectory first, so that it exists even when the analysis fails
tmp = outfile + ".traj.tmp"
with open(tmp, "w") as f:
    f.write("# iter time x1 x2 v1 v2 fx1 nreal  (x after step iter; v = mid-step velocity)\n")
    for r_ in rows:
        f.write("%d %.17g %.17g %.17g %.17g %.17g %.17g %d\n" % r_)
os.rename(tmp, outfile + ".traj")

# --- analysis ---
def overlap(row):
    return d - (row[3] - row[2])
cross = []
for a, b in zip(rows[:-1], rows[1:]):
    da, db = overlap(a), overlap(b)
    if (da <= 0 < db) or (da > 0 >= db):
        cross.append(a[1] + (b[1] - a[1]) * (0 - da) / (db - da))
if len(cross) != 2:
    fail(3, "expected 2 overlap zero crossings, found %d" % len(cross))
tc_meas = cross[1] - cross[0]
vrel_in = rows[0][5] - rows[0][4]
vrel_out = rows[-1][5] - rows[-1][4]
e_meas = -vrel_out / vrel_in
# analytic end of the (clipped) force: k x + g0 x' = 0 at w t = pi - atan(g0 w / (k - g0 beta))
beta = g0 / (2 * meff)
tf_an = (math.pi - math.atan(g0 * w / (k - g0 * beta))) / w
# force clipping: any step with an attractive force on body 1 (positive fx) while overlapping?
max_attr = max(r_[6] for r_ in rows)
# first step where the force is zero while still overlapping (end of force, clipped)
# the force recorded after step n was evaluated at x((n-1) dt): bracket its zero between
# the last evaluation point with a nonzero force and the first with zero force
tf_lo = tf_hi = float("nan")
for j in range(1, len(rows)):
    a = rows[j]
    if overlap(rows[j - 1]) > 0 and a[6] == 0.0 and rows[j - 1][1] > cross[0] + tc / 2:
        tf_hi = rows[j - 1][1] - cross[0]; tf_lo = rows[j - 2][1] - cross[0]; break

# clipped analytic solution (force max(0, k x + g0 x')) by fine RK4 integration
def clipped():
    h = tc / 2e5
    x, v, t = 0.0, vrel, 0.0
    def acc(x, v):
        f = k * x + g0 * v
        return -max(f, 0.0) / meff if x > 0 else 0.0
    while True:
        k1x, k1v = v, acc(x, v)
        k2x, k2v = v + h / 2 * k1v, acc(x + h / 2 * k1x, v + h / 2 * k1v)
        k3x, k3v = v + h / 2 * k2v, acc(x + h / 2 * k2x, v + h / 2 * k2v)
        k4x, k4v = v + h * k3v, acc(x + h * k3x, v + h * k3v)
        xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if t > 0 and xn <= 0:
            tz = t + h * x / (x - xn)
            return tz, -vn / vrel
        x, v, t = xn, vn, t + h
tc_clip, e_clip = clipped()

out = []
out.append("mode = %s" % mode)
out.append("divisor = %.17g" % divisor)
out.append("dt = %.17g" % dt)
out.append("nsteps = %d" % nsteps)
out.append("mass = %.17g" % O.bodies[b1].state.mass)
out.append("mass_expected = %.17g" % m)
out.append("meff = %.17g" % meff)
out.append("phys_kn = %.17g" % phys_seen[0])
out.append("phys_cn = %.17g" % phys_seen[1])
out.append("phys_ks = %.17g" % phys_seen[2])
out.append("phys_cs = %.17g" % phys_seen[3])
out.append("tc_analytic_unclipped = %.17g" % tc)
out.append("e_analytic_unclipped = %.17g" % e_an)
out.append("tc_analytic_clipped = %.17g" % tc_clip)
out.append("e_analytic_clipped = %.17g" % e_clip)
out.append("contact_start = %.17g" % cross[0])
out.append("contact_start_expected = %.17g" % ((gap0) / vrel))
out.append("tc_measured = %.17g" % tc_meas)
out.append("e_measured = %.17g" % e_meas)
out.append("tc_relerr_vs_unclipped = %.6e" % (tc_meas / tc - 1))
out.append("e_relerr_vs_unclipped = %.6e" % (e_meas / e_an - 1))
out.append("tc_relerr_vs_clipped = %.6e" % (tc_meas / tc_clip - 1))
out.append("e_relerr_vs_clipped = %.6e" % (e_meas / e_clip - 1))
out.append("max_fx_on_body1 = %.17g" % max_attr)
out.append("force_duration_analytic = %.17g" % tf_an)
out.append("force_duration_measured_bracket = %.17g %.17g" % (tf_lo, tf_hi))
txt = "\n".join(x for x in out if x) + "\n"
tmp = outfile + ".tmp"
with open(tmp, "w") as f:
    f.write(txt)
os.rename(tmp, outfile)
sys.stdout.write(txt)
if not (0.9 < e_meas < 1.0 and 0.5 * tc < tc_meas < 1.5 * tc):
    fail(3, "implausible result")
