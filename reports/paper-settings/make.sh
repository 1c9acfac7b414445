#!/bin/bash
# Writes this folder (or $OUT) from the run stores of sessions 10 and 11
# (nothing is run: every campaign with --status). Stores: /work/store (the
# paper campaign and its --branch-set arms), /work/stores/fill39 (the 39 mm
# fill), /work/stores/k100 (k = 100 N/m).
set -e
cd "$(dirname "$0")/../.."
W=${WETCELL:-target/release/wetcell}
O=${OUT:-reports/paper-settings}
$W campaign --profile paper --store /work/store --vb 0nl,4.2nl,14nl,75nl,140nl,200nl --direct 200nl --precision 0.035 --status --out $O/base
$W campaign --profile paper --store /work/store --vb 0nl,200nl --branch-set contact.bridge.radius=reduced --precision 0.045 --status --out $O/radius-reduced
$W campaign --profile paper --store /work/store --vb 0nl,200nl --branch-set contact.normal.damping=2e-3 --precision 0.045 --status --out $O/damping-2e-3
$W campaign --profile harness/profiles/variants/paper-fill39.toml --store /work/stores/fill39 --vb 0nl,200nl --precision 0.06 --pre-precision 0.06 --status --out $O/fill-39mm
$W campaign --profile paper --set contact.normal.stiffness=100 --store /work/stores/k100 --vb 0nl,200nl --precision 0.06 --pre-precision 0.06 --status --out $O/k-100
$W campaign --profile paper --store /work/store --vb 0nl,200nl --branch-set contact.tangential.friction=0 --precision 0.06 --status --out $O/friction-0
$W effects --base paper=$O/base/campaign.json \
  --variant "contact.bridge.radius=reduced=$O/radius-reduced/campaign.json" \
  --variant "contact.normal.damping=2e-3=$O/damping-2e-3/campaign.json" \
  --variant "fill 39 mm (paper-fill39.toml)=$O/fill-39mm/campaign.json" \
  --variant "contact.normal.stiffness=100=$O/k-100/campaign.json" \
  --variant "contact.tangential.friction=0=$O/friction-0/campaign.json" \
  --out $O
# Kept small for the repository: the arms' maps, HTML and field tables are
# left out (make.sh writes them again); the base keeps its report and the
# fields of its dry and 200 nl runs as the example for replotting.
for a in radius-reduced damping-2e-3 fill-39mm k-100 friction-0; do
  rm -f $O/$a/report/index.html $O/$a/report/figures/map_* $O/$a/report/fields/*
done
rm -f $O/base/report/figures/map_* $O/base/report/index.html
find $O/base/report/fields -name '*.csv' ! -name '*-0nl-*' ! -name '*-200nl-*' -delete
