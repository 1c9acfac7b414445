#!/bin/bash
# Re-runs every deck (each < 1 s, 1 core) and the Python cross-checks.
set -u
cd "$(dirname "$0")"
r1(){ tag=$1; shift; timeout 20 lmp -nocite -log log.$tag -screen none -var TAG $tag "$@" -in in.pair_static; echo "rc=$? $tag"; }
M1=1.909859317102744; M5=9.54929658551372
r1 A_vel_m1      -var DAMP velocity -var DENS2 $M1 -var LIMIT "" -var V1X 0.1 -var V1Y 0 -var OM2Z 0 -var MU 0.5 -var NSTEP 1
r1 B_vel_m5      -var DAMP velocity -var DENS2 $M5 -var LIMIT "" -var V1X 0.1 -var V1Y 0 -var OM2Z 0 -var MU 0.5 -var NSTEP 1
r1 C_massvel_m5  -var DAMP mass_velocity -var DENS2 $M5 -var LIMIT "" -var V1X 0.1 -var V1Y 0 -var OM2Z 0 -var MU 0.5 -var NSTEP 1
r1 D_sep_nolimit -var DAMP velocity -var DENS2 $M1 -var LIMIT "" -var V1X -2.0 -var V1Y 0 -var OM2Z 0 -var MU 0.5 -var NSTEP 1
r1 E_sep_limit   -var DAMP velocity -var DENS2 $M1 -var LIMIT limit_damping -var V1X -2.0 -var V1Y 0 -var OM2Z 0 -var MU 0.5 -var NSTEP 1
r1 F_slide       -var DAMP velocity -var DENS2 $M1 -var LIMIT "" -var V1X 0.1 -var V1Y 1.0 -var OM2Z 0 -var MU 0.5 -var NSTEP 4
r1 G_slide_sep   -var DAMP velocity -var DENS2 $M1 -var LIMIT "" -var V1X -2.0 -var V1Y 1.0 -var OM2Z 0 -var MU 0.5 -var NSTEP 1
r1 G2_slide_sep_limit -var DAMP velocity -var DENS2 $M1 -var LIMIT limit_damping -var V1X -2.0 -var V1Y 1.0 -var OM2Z 0 -var MU 0.5 -var NSTEP 1
r1 H_omega_stick -var DAMP velocity -var DENS2 $M1 -var LIMIT "" -var V1X 0.0 -var V1Y 0.0 -var OM2Z 2.0 -var MU 100 -var NSTEP 3
r1 I_run0        -var DAMP velocity -var DENS2 $M1 -var LIMIT "" -var V1X 0.0 -var V1Y 0.0 -var OM2Z 2.0 -var MU 100 -var NSTEP 0
r1 J_run0_slide  -var DAMP velocity -var DENS2 $M1 -var LIMIT "" -var V1X 0.1 -var V1Y 1.0 -var OM2Z 0 -var MU 0.5 -var NSTEP 0
timeout 20 lmp -nocite -log log.K_slide_then_stop -screen none -var TAG K_slide_then_stop -var DAMP velocity -var DENS2 $M1 -var LIMIT "" -var V1X 0.1 -var V1Y 1.0 -var OM2Z 0 -var MU 0.5 -var NSTEP 3 -in in.pair_static_stop; echo "rc=$? K"
timeout 20 lmp -nocite -log log.wall -screen none -in in.wall_static; echo "rc=$? wall_static"
for nw in off on; do timeout 20 lmp -nocite -log log.exclude.$nw -screen none -var NEWTON $nw -in in.exclude; echo "rc=$? exclude $nw"; done
for t in dyn_pair dyn_wall dyn_move dyn_pair_newton_on dyn_pair_local; do timeout 60 lmp -nocite -log log.$t -screen none -in in.$t; echo "rc=$? $t"; done
timeout 20 lmp -nocite -log log.dyn_pair_novel -screen none -in in.dyn_pair_novel; echo "rc=$? (expected 1) novel"
cmp dyn_pair.dump dyn_pair_newton_on.dump && echo "newton on == newton off (bitwise)"
python3 check_dyn.py pair alt
python3 check_dyn.py wall alt
python3 check_dyn.py move
