#!/usr/bin/env bash
# Runs the paper study's simulations not yet committed, as two queues of one core each, in the
# order of scripts/paper/paper_plan.txt (one line per simulation: `QUEUE CAMPAIGN SIM`, QUEUE
# a or b; `#` starts a comment). Each queue reads that file again before each simulation and takes
# its first line whose summary is not in results/paper/runs/<campaign>/, so an edit of the
# file (a new priority, a new campaign) takes effect at the next simulation without a
# restart. Start it again after any interruption or on a fresh machine: finished simulations
# are skipped, unfinished ones resume from their checkpoints if the run folders are still
# there, and start again otherwise (scripts/paper/paper_queue.sh).
#
#   bash scripts/paper/paper_plan.sh BINARY RUNS_DIR [PLAN]
#
# BINARY    a copy of the binary of a named commit (dembreak-<commit>), so that work on the
#           code does not change the study half-way
# RUNS_DIR  where the run folders go: RUNS_DIR/<campaign>-a and RUNS_DIR/<campaign>-b, one per
#           queue (not committed)
# PLAN      the plan file (default scripts/paper/paper_plan.txt)
#
# Logs: RUNS_DIR/plan-a.log and RUNS_DIR/plan-b.log. A simulation that does not end (its
# queue stops on it) is skipped by that queue until the plan is started again.
set -uo pipefail
[ $# -ge 2 ] && [ $# -le 3 ] || { echo "usage: $0 BINARY RUNS_DIR [PLAN]" >&2; exit 2; }
bin=$(realpath "$1"); runs=$2
cd "$(dirname "$0")/../.."
plan=$(realpath "${3:-scripts/paper/paper_plan.txt}")
[ -f "$plan" ] || { echo "$0: no plan file $plan" >&2; exit 2; }
mkdir -p "$runs"
next() {  # next LETTER SKIPPED: the first "CAMPAIGN SIM" of LETTER not committed nor skipped
    local letter=$1 skipped=$2 q campaign sim rest
    while read -r q campaign sim rest; do
        [ "$q" = "$letter" ] || continue
        [ -f "results/paper/runs/$campaign/$sim.json" ] && continue
        case " $skipped " in *" $campaign:$sim "*) continue ;; esac
        echo "$campaign $sim"; return 0
    done < <(sed 's/#.*//' "$plan")
    return 1
}
queue() {  # queue LETTER
    local letter=$1 skipped="" item campaign sim
    while item=$(next "$letter" "$skipped"); do
        campaign=${item% *}; sim=${item#* }
        if ! bash scripts/paper/paper_queue.sh "$bin" "campaigns/$campaign.yaml" "$runs/$campaign-$letter" "$sim"; then
            echo "[$(date -u +%FT%TZ)] $campaign $sim: the queue stopped (see its log); skipped until the plan starts again" >&2
            skipped="$skipped $campaign:$sim"
        fi
    done
    echo "[$(date -u +%FT%TZ)] queue $letter: nothing left in $plan"
}
queue a >>"$runs/plan-a.log" 2>&1 &
queue b >>"$runs/plan-b.log" 2>&1 &
wait
