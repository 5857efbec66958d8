#!/usr/bin/env bash
# The paper study's simulations not yet committed, in priority order, as two queues of one
# core each (scripts/paper_queue.sh, which skips every simulation whose summary is already in
# results/paper/runs/). Start it again after any interruption or on a fresh machine: finished
# simulations are skipped, unfinished ones resume from their checkpoints if the run folders
# are still there, and start again otherwise.
#
#   bash scripts/paper_plan.sh BINARY RUNS_DIR
#
# BINARY    a copy of the study's binary (results/paper/README.md, "Commands": 54422bd)
# RUNS_DIR  where the run folders go: RUNS_DIR/<campaign>-a and RUNS_DIR/<campaign>-b, one per
#           queue (not committed)
#
# Logs: RUNS_DIR/plan-a.log and RUNS_DIR/plan-b.log. Priority: the 3 seeds of `paper`, then
# the m sweep with one seed per modulus (the fit of the NCL slope against m/6 needs moduli
# other than 3.3), then its second seeds, then `paper-limit` and `paper-fines`.
set -uo pipefail
[ $# -eq 2 ] || { echo "usage: $0 BINARY RUNS_DIR" >&2; exit 2; }
bin=$(realpath "$1"); runs=$2
cd "$(dirname "$0")/.."
mkdir -p "$runs"
queue() {  # queue LETTER CAMPAIGN:SIM...
    local letter=$1; shift
    local item campaign sim
    for item in "$@"; do
        campaign=${item%%:*}; sim=${item#*:}
        bash scripts/paper_queue.sh "$bin" "campaigns/$campaign.yaml" "$runs/$campaign-$letter" "$sim" \
            || echo "[$(date -u +%FT%TZ)] $campaign $sim: the queue stopped (see its log); going on" >&2
    done
}
queue a paper:p-m3.3-s3 \
    paper-m-sweep:fmax-m5-s1 paper-m-sweep:fmax-m8-s1 \
    paper-m-sweep:q-m5-s2 paper-m-sweep:fmax-m5-s2 paper-m-sweep:q-m8-s2 \
    paper-limit:q-m3.3-s2 paper-limit:fmax-m3.3-s1 paper-limit:sigma1-m3.3-s1 paper-limit:p-m3.3-s1 \
    paper-limit:fmax-m3.3-s3 paper-limit:sigma1-m3.3-s3 paper-limit:p-m3.3-s3 \
    paper-fines:fmax-m3.3-s1 paper-fines:q-m3.3-s3 paper-fines:fmax-m3.3-s3 \
    >>"$runs/plan-a.log" 2>&1 &
queue b paper:p-m3.3-s2 \
    paper-m-sweep:q-m2.5-s1 paper-m-sweep:q-m5-s1 paper-m-sweep:fmax-m2.5-s1 \
    paper-m-sweep:q-m2.5-s2 paper-m-sweep:fmax-m2.5-s2 paper-m-sweep:fmax-m8-s2 \
    paper-limit:q-m3.3-s3 paper-limit:fmax-m3.3-s2 paper-limit:sigma1-m3.3-s2 paper-limit:p-m3.3-s2 \
    paper-fines:q-m3.3-s2 paper-fines:fmax-m3.3-s2 \
    >>"$runs/plan-b.log" 2>&1 &
wait
