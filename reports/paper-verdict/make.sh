#!/bin/bash
# Writes pool.md, pool.json and pool_cohesion.json of this folder (or $OUT):
# the verdicts of T0, b, b', c0, a, a' and mu of the paper profile pooled
# over every replica of the paper campaign whose campaign.json is committed
# here (issue 16, item 4). Nothing is run and no store is needed: `pool`
# reads the committed campaign.json files, the time series beside them and,
# for the cohesion, report/summary.json beside them.
#
# The replicas (all with the paper profile's defaults):
#   seed 1      reports/paper-settings/base (session 11: pre-shear, branches
#               from 9 s at 0 to 200 nl)
#   seed 1'     seed1-200nl-from-10s (session 12: the same pre-shear key,
#               run again to 10 s on a new machine, a 200 nl branch from 10 s;
#               the pre-shear is the same run as seed 1's and enters once)
#   seed N      seedN (run.seed = N: its own preparation, pre-shear, branches)
#
# Seeds 3 and 4 ran --vb 200nl until session 16, then --vb 0nl,200nl (the
# dry continuation pairs with the wet branch at the same times: b from
# paired differences, analysis/paired.rs); new replicas should run
# --vb 0nl,200nl from the start. Seeds 8, 9 and 11: --pair-precision 0.15
# against their own difference (the pair stops together once its paired
# difference is precise; that rule biases the stopped difference up by
# some 4 %). Seeds 10, 12 and on (session 23): the SE at most 20 % of the
# paper's b V_b^(1/3), a bound fixed before the runs, e.g.
#   wetcell campaign --profile paper --set run.seed=10 --store /work/stores/seed10 \
#     --vb 0nl,200nl --precision 0.03 --pre-precision 0.05 --pair-precision 0.2 \
#     --pair-yardstick paper --cores 1 --checkpoint-every 300
#
# A replica's campaign.json is written from its store, while the store
# exists (stores do not outlive a session's machine), with the command that
# ran it plus --status, for example
#   wetcell campaign --profile paper --set run.seed=3 --store /work/stores/seed3 \
#     --vb 200nl --precision 0.02 --pre-precision 0.05 --status --out $O/seed3
# STATUS="3 4" does that first for those seeds from /work/stores/seedN
# (with WETCELL_STATUS=BIN, the binary whose physics version the keys hold).
set -e
cd "$(dirname "$0")/../.."
W=${WETCELL:-target/release/wetcell}
# The binary that reads the stores (its physics version must be the one
# their keys hold; seeds 3 and 4: physics 1, /work/bin/wetcell-s15).
WS=${WETCELL_STATUS:-$W}
O=${OUT:-reports/paper-verdict}
for s in ${STATUS:-}; do
  $WS campaign --profile paper --set run.seed=$s --store /work/stores/seed$s \
    --vb ${VB:-0nl,200nl} --precision 0.02 --pre-precision 0.05 --status --out "$O/seed$s"
  # The band fits for the cohesion pool: this wetcell's report of the
  # store's finished branches (the report reads run directories, whatever
  # physics version wrote them), kept as summary.json and report.md only.
  rm -rf "$O/seed$s/report"
  dirs=()
  for d in /work/stores/seed$s/runs/*/branch-*; do
    [ -f "$d/summary.json" ] && dirs+=("$d")
  done
  if [ ${#dirs[@]} -ge 2 ]; then
    $W report "${dirs[@]}" --out "$O/seed$s/report"
    find "$O/seed$s/report" -mindepth 1 -maxdepth 1 ! -name summary.json ! -name report.md -exec rm -rf {} +
  fi
done
args=(--campaign "seed 1 (session 11, branches from 9 s)=reports/paper-settings/base/campaign.json")
[ -f "$O/seed1-200nl-from-10s/campaign.json" ] &&
  args+=(--campaign "seed 1, 200 nl from 10 s=$O/seed1-200nl-from-10s/campaign.json")
# In the seeds' order (seed 2 before seed 11).
for f in $(printf '%s\n' "$O"/seed[0-9]*/campaign.json | sort -V); do
  n=$(basename "$(dirname "$f")")
  case $n in *-*) continue ;; esac
  args+=(--campaign "seed ${n#seed}=$f")
done
$W pool "${args[@]}" --out "$O"
