#!/bin/bash
# Writes this folder (or $OUT) from the run stores of sessions 10 to 12
# (nothing is run: every campaign with --status). Stores: /work/store (the
# paper campaign and its --branch-set arms), /work/stores/fill39 (the 39 mm
# fill), /work/stores/k100 (k = 100 N/m), /work/stores/d22 (the paper's
# 2.2 mm mean diameter). Session 12 ran on a new machine: its /work/store
# holds the pre-shear again (same key, same bits up to the 9 s branch
# point of session 11) and the k_t arm only; an arm whose store is gone
# keeps its committed campaign.json, which `effects` reads.
# ARMS="kt-120 d-2.2mm" writes only those arms (default: all), then the
# effects table from every committed campaign.json.
set -e
cd "$(dirname "$0")/../.."
W=${WETCELL:-target/release/wetcell}
O=${OUT:-reports/paper-settings}
ARMS=${ARMS:-base radius-reduced damping-2e-3 fill-39mm k-100 friction-0 kt-120 d-2.2mm}
arm() {
  local name=$1
  shift
  case " $ARMS " in *" $name "*) $W campaign "$@" --out "$O/$name" ;; esac
}
arm base --profile paper --store /work/store --vb 0nl,4.2nl,14nl,75nl,140nl,200nl --direct 200nl --precision 0.035 --status
arm radius-reduced --profile paper --store /work/store --vb 0nl,200nl --branch-set contact.bridge.radius=reduced --precision 0.045 --status
arm damping-2e-3 --profile paper --store /work/store --vb 0nl,200nl --branch-set contact.normal.damping=2e-3 --precision 0.045 --status
arm fill-39mm --profile harness/profiles/variants/paper-fill39.toml --store /work/stores/fill39 --vb 0nl,200nl --precision 0.06 --pre-precision 0.06 --status
arm k-100 --profile paper --set contact.normal.stiffness=100 --store /work/stores/k100 --vb 0nl,200nl --precision 0.06 --pre-precision 0.06 --status
arm friction-0 --profile paper --store /work/store --vb 0nl,200nl --branch-set contact.tangential.friction=0 --precision 0.06 --status
arm kt-120 --profile paper --store /work/store --vb 0nl,200nl --branch-set contact.tangential.stiffness=120 --precision 0.06 --pre-precision 0.07 --status
arm d-2.2mm --profile paper --set particles.size.d_min=1.4667e-3 --set particles.size.d_max=2.9333e-3 --store /work/stores/d22 --vb 0nl,200nl --precision 0.06 --pre-precision 0.07 --status
$W effects --base paper=$O/base/campaign.json \
  --variant "contact.bridge.radius=reduced=$O/radius-reduced/campaign.json" \
  --variant "contact.normal.damping=2e-3=$O/damping-2e-3/campaign.json" \
  --variant "fill 39 mm (paper-fill39.toml)=$O/fill-39mm/campaign.json" \
  --variant "contact.normal.stiffness=100=$O/k-100/campaign.json" \
  --variant "contact.tangential.friction=0=$O/friction-0/campaign.json" \
  --variant "contact.tangential.stiffness=120=$O/kt-120/campaign.json" \
  --variant "mean d 2.2 mm (d 1.4667-2.9333 mm)=$O/d-2.2mm/campaign.json" \
  --out $O
# Kept small for the repository: the arms' maps, HTML and field tables are
# left out (make.sh writes them again); the base keeps its report and the
# fields of its dry and 200 nl runs as the example for replotting.
for a in $ARMS; do
  [ "$a" = base ] && continue
  rm -f $O/$a/report/index.html $O/$a/report/figures/map_* $O/$a/report/fields/*
done
case " $ARMS " in *" base "*)
  rm -f $O/base/report/figures/map_* $O/base/report/index.html
  find $O/base/report/fields -name '*.csv' ! -name '*-0nl-*' ! -name '*-200nl-*' -delete ;;
esac
