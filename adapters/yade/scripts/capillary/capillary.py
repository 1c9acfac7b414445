# wetcell YADE research script, case 3: capillary pull-off with ViscElCapMat, Willett_analytic.
# Run headless:  yade -n -x -j1 capillary.py VB_NL MODE OUTPREFIX [EVERY [R2]]
#   VB_NL   bridge volume in nanolitres (20, 200, ...)
#   MODE    pull     : start overlapping by 5e-6 m, pull apart at 0.01 m/s (relative)
#           approach : start at a gap of 5e-5 m, move together at 0.01 m/s, then keep going
#                      into contact (checks that no bridge acts before contact)
#   EVERY   write every EVERY-th sampled step to OUTPREFIX.force (default 1; analysis uses all)
#   R2      radius of the second sphere in m (default 1.1e-3; the first one is 1.1e-3)
# Writes OUTPREFIX.force (gap, forces) and OUTPREFIX.summary. Exit 0 ok, 2 bad args, 3 check failed.
import sys, os, math

def fail(code, msg):
    sys.stderr.write("capillary.py: " + msg + "\n")
    sys.exit(code)

if len(sys.argv) not in (4, 5, 6) or sys.argv[2] not in ("pull", "approach"):
    fail(2, "usage: capillary.py VB_NL pull|approach OUTPREFIX [EVERY]")
vb = float(sys.argv[1]) * 1e-12         # 1 nl = 1e-12 m^3
mode, prefix = sys.argv[2], sys.argv[3]
every = int(sys.argv[4]) if len(sys.argv) >= 5 else 1
r1 = 1.1e-3
r2 = float(sys.argv[5]) if len(sys.argv) == 6 else 1.1e-3
rho = 2000.0
k, g0 = 120.0, 0.5e-3
gamma, theta_deg = 0.02, 20.0
th = math.radians(theta_deg)
vpull = 0.01
dt = 1e-6

# Capillary parameters must be identical on both materials (else std::runtime_error -> abort 134).
mat = O.materials.append(ViscElCapMat(kn=2 * k, cn=2 * g0, ks=0.0, cs=0.0, frictionAngle=0.0,
                                      density=rho, Capillar=True, Vb=vb, gamma=gamma,
                                      theta=theta_deg,       # degrees (converted with pi/180)
                                      dcap=0.0, CapillarType="Willett_analytic"))
if mode == "pull":
    s0 = -5e-6; v = vpull
else:
    s0 = 5e-5; v = -vpull
b1 = O.bodies.append(sphere((-r1, 0, 0), r1, material=mat, fixed=True))
b2 = O.bodies.append(sphere((r2 + s0, 0, 0), r2, material=mat, fixed=True))
# non-dynamic bodies keep the velocity they are given; NewtonIntegrator moves them by vel*dt
O.bodies[b1].state.vel = Vector3(-v / 2, 0, 0)
O.bodies[b2].state.vel = Vector3(v / 2, 0, 0)

rows = []
def sample():
    # between InteractionLoop and NewtonIntegrator: gap and forces belong together
    p1 = O.bodies[b1].state.pos[0]; p2 = O.bodies[b2].state.pos[0]
    gap = (p2 - p1) - (r1 + r2)
    pen = float("nan"); active = -1
    I = O.interactions[b1, b2] if O.interactions.has(b1, b2) else None
    if I is not None and I.isReal:
        pen = I.geom.penetrationDepth
        active = int(I.phys.liqBridgeActive)
    rows.append((O.iter, O.time, gap, pen, O.forces.f(b1)[0], O.forces.f(b2)[0],
                 active, O.interactions.countReal()))

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                    [Ip2_ViscElCapMat_ViscElCapMat_ViscElCapPhys()],
                    [Law2_ScGeom_ViscElCapPhys_Basic()]),
    PyRunner(command="sample()", iterPeriod=1, initRun=True),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
]
O.dt = dt

# analytic values
R = 2 * r1 * r2 / (r1 + r2)
F0 = 2 * math.pi * gamma * R * math.cos(th)
def f_paper(s):
    S = s * math.sqrt(R / vb)
    return F0 / (1 + 1.05 * S + 2.5 * S * S)
sc_paper = (1 + th / 2) * vb ** (1.0 / 3.0)
sc_yade = (1 + th / 2) * (vb ** (1.0 / 3.0) + 0.1 * vb ** (2.0 / 3.0) / R)

if mode == "pull":
    nsteps = int(math.ceil((1.3 * sc_yade - s0) / vpull / dt))
else:
    nsteps = int(math.ceil((s0 + 2e-5) / vpull / dt))
O.run(nsteps, True)

tmp = prefix + ".force.tmp"
with open(tmp, "w") as f:
    f.write("# r1 %.17g r2 %.17g Vb %.17g\n" % (r1, r2, vb))
    f.write("# iter time gap(from positions) penetrationDepth(geom; nan = no interaction) f1x f2x "
            "liqBridgeActive(-1 = no interaction) n_real   [sampled after InteractionLoop]\n")
    for j, r_ in enumerate(rows):
        if j % every == 0 or j == len(rows) - 1:
            f.write("%d %.17g %.17g %.17g %.17g %.17g %d %d\n" % r_)
os.rename(tmp, prefix + ".force")

out = ["mode = %s" % mode, "r1 = %.17g, r2 = %.17g" % (r1, r2), "Vb = %.17g m^3" % vb, "R_eff = %.17g" % R, "dt = %.17g" % dt,
       "nsteps = %d" % nsteps, "F0 = 2 pi gamma R cos(theta) = %.17g" % F0,
       "sc_paper = (1+theta/2) Vb^(1/3) = %.17g" % sc_paper,
       "sc_yade = (1+theta/2)(Vb^(1/3)+0.1 Vb^(2/3)/R) = %.17g" % sc_yade]
ok = True
if mode == "pull":
    sep = [r_ for r_ in rows if r_[2] > 0]
    cont = [r_ for r_ in rows if r_[2] <= 0]
    # in contact: force on body 1 should be -(k*pen + g0*vn) clipped (vn = -vpull here, pulling)
    fc = [(r_[2], r_[4]) for r_ in cont]
    out.append("in-contact samples = %d; f1x range %.17g .. %.17g" % (len(fc), min(x[1] for x in fc), max(x[1] for x in fc)))
    pred = [-max(k * (-g) + g0 * (-vpull), 0.0) for g, _ in fc]
    out.append("max |f1x - (-max(k*pen - g0*v,0))| in contact = %.6e" % max(abs(a[1] - b) for a, b in zip(fc, pred)))
    bridge = [r_ for r_ in sep if r_[4] != 0.0]
    nobridge = [r_ for r_ in sep if r_[4] == 0.0]
    if not bridge:
        fail(3, "no capillary force after separation")
    last = max(bridge, key=lambda r_: r_[2]); first_no = min((r_ for r_ in nobridge if r_[2] > last[2]), key=lambda r_: r_[2])
    out.append("rupture: last gap with force %.10e, first gap without %.10e" % (last[2], first_no[2]))
    out.append("rupture vs sc_yade: %.6e (rel), vs sc_paper: %.6e (rel)" % (last[2] / sc_yade - 1, last[2] / sc_paper - 1))
    out.append("force at first separated sample: gap %.6e f1x %.17g paper %.17g" % (bridge[0][2], bridge[0][4], f_paper(bridge[0][2])))
    out.append("force just before rupture: f1x %.17g, paper eq.2 at that gap %.17g, paper at sc_paper %.17g" % (last[4], f_paper(last[2]), f_paper(sc_paper)))
    # compare with eq. 2 using the geometry's own gap (-penetrationDepth)
    err = max(abs(r_[4] / f_paper(-r_[3]) - 1) for r_ in bridge)
    err2 = max(abs(r_[4] / f_paper(r_[2]) - 1) for r_ in bridge)
    out.append("max rel. dev. from paper eq. 2 (gap = -penetrationDepth) = %.6e" % err)
    out.append("max rel. dev. from paper eq. 2 (gap from positions) = %.6e" % err2)
    out.append("antisymmetry max |f1x + f2x| = %.3e" % max(abs(r_[4] + r_[5]) for r_ in rows))
    out.append("interaction after rupture: n_real at end = %d" % rows[-1][7])
    out.append("F at gap ~0+ vs F0: %.6e rel" % (bridge[0][4] / F0 - 1))
    ok = err < 1e-9 and abs(last[2] / sc_yade - 1) < 1e-3
else:
    before = [r_ for r_ in rows if r_[2] > 0]
    out.append("approach: samples with gap>0: %d, max |f1x| there = %.3e" % (len(before), max(abs(r_[4]) for r_ in before)))
    cont = [r_ for r_ in rows if r_[2] <= 0]
    out.append("in contact samples = %d, f1x at end = %.6e (spring+damper, repulsive = negative)" % (len(cont), cont[-1][4] if cont else float("nan")))
    ok = max(abs(r_[4]) for r_ in before) == 0.0
txt = "\n".join(out) + "\n"
tmp = prefix + ".summary.tmp"
with open(tmp, "w") as f:
    f.write(txt)
os.rename(tmp, prefix + ".summary")
sys.stdout.write(txt)
if not ok:
    fail(3, "check failed")
