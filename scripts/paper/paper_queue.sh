#!/usr/bin/env bash
# Runs simulations of a campaign one after the other on one core, and keeps the summary of
# each finished one in the repository, so that what a lost machine takes is only the
# unfinished simulation (its checkpoint). Resumable: run the same command again and an
# interrupted simulation continues from its checkpoint; finished ones are skipped, and so is
# a simulation whose summary results/paper/runs/<campaign name>/<sim>.json is already
# committed (on a fresh machine whose run folder is gone; PAPER_QUEUE_RERUN=1 runs it again).
#
#   bash scripts/paper/paper_queue.sh BINARY CAMPAIGN.yaml RUN_DIR SIM...
#
# BINARY    a copy of the dembreak binary of a named commit (e.g. dembreak-<commit>),
#           so that work on the code does not change a study half-way
# RUN_DIR   the campaign's output folder (HDF5 files, checkpoints, logs; not committed)
# SIM       simulation names as `dembreak validate CAMPAIGN.yaml` lists them
#
# Writes RUN_DIR/<sim>.log (the simulation's log lines) and, when a simulation has ended
# (done, or stopped by a guard, or failed), into results/paper/runs/<campaign name>/:
#   <sim>.json      `dembreak summary --json` of that simulation's file alone
#   <sim>.run.json  its compact record (scripts/compact.py: series and size classes), which
#                   scripts/figures.py draws where the HDF5 file is gone
#   <sim>.binary    the name of the binary that ran it
# Runs at nice 10 (PAPER_QUEUE_NICE), so that builds and tests beside it keep their speed.
# Needs the project's Python environment (bash scripts/setup.sh). Run two queues side by side
# for two cores.
set -euo pipefail
[ $# -ge 4 ] || { echo "usage: $0 BINARY CAMPAIGN.yaml RUN_DIR SIM..." >&2; exit 2; }
bin=$(realpath "$1"); campaign=$2; dir=$3; shift 3
repo=$(cd "$(dirname "$0")/../.." && pwd)
name=$(sed -n 's/^name: *//p' "$campaign" | head -1)
out="$repo/results/paper/runs/$name"
mkdir -p "$dir" "$out"
for sim in "$@"; do
    if [ -f "$out/$sim.json" ] && [ "${PAPER_QUEUE_RERUN:-0}" != 1 ]; then
        echo "[$(date -u +%FT%TZ)] $sim: skipped, its summary is in $out"
        continue
    fi
    echo "[$(date -u +%FT%TZ)] $sim: start ($bin)"
    # A failed simulation is an outcome to record, not a reason to stop the queue.
    # --extend: a folder made before a change of stop limits only (stop.*, stop_by_criterion)
    # continues under the new ones; any other change of the campaign is still refused.
    nice -n "${PAPER_QUEUE_NICE:-10}" "$bin" run "$campaign" --out "$dir" --sim "$sim" --log --threads 1 --extend \
        >>"$dir/$sim.log" 2>&1 || true
    state=$("$bin" status "$dir" | awk -v s="$sim" '$1 == s {print $2}')
    echo "[$(date -u +%FT%TZ)] $sim: $state"
    case "$state" in
        running|pending|interrupted|"") echo "$sim did not end (state '$state'); stopping the queue" >&2; exit 1 ;;
    esac
    one=$(mktemp -d)
    ln -s "$(realpath "$dir/$sim.h5")" "$one/$sim.h5"
    # The file field names the HDF5 file alone: its folder was a temporary one.
    "$bin" summary "$one" --json | sed -E 's#^( *"file": ")[^"]*/#\1#' >"$out/$sim.json.tmp"
    mv "$out/$sim.json.tmp" "$out/$sim.json"
    "$repo/scripts/python" "$repo/scripts/compact.py" "$dir/$sim.h5" "$out/$sim.run.json"
    echo "$(basename "$bin")" >"$out/$sim.binary"
    rm -rf "$one"
done
