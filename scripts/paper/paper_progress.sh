#!/usr/bin/env bash
# Keeps the state of a campaign's unfinished simulations in the repository, so that a change
# of machine loses at most the work since the last call (the checkpoints themselves stay in
# the run folder). For each simulation of RUN_DIR that has not ended, writes into
# results/paper/progress/<campaign name>/: <sim>.json (`dembreak summary --json` of its file
# as it stands, status "running" or "interrupted") and <sim>.run.json (scripts/compact.py).
# Removes the progress files of simulations that have ended (their final summaries are in
# results/paper/runs/, written by scripts/paper/paper_queue.sh).
#
#   bash scripts/paper/paper_progress.sh BINARY RUN_DIR
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 BINARY RUN_DIR" >&2; exit 2; }
bin=$(realpath "$1"); dir=$2
repo=$(cd "$(dirname "$0")/../.." && pwd)
name=$(sed -n 's/^name: *//p' "$dir/campaign.yaml" | head -1)
out="$repo/results/paper/progress/$name"
mkdir -p "$out"
"$bin" status "$dir" | awk 'NF > 2 && $2 != "" {print $1, $2}' | while read -r sim state; do
    case "$state" in
        running|interrupted)
            [ -f "$dir/$sim.h5" ] || continue
            one=$(mktemp -d)
            ln -s "$(realpath "$dir/$sim.h5")" "$one/$sim.h5"
            # The file field names the HDF5 file alone: its folder is a temporary one.
            "$bin" summary "$one" --json | sed -E 's#^( *"file": ")[^"]*/#\1#' >"$out/$sim.json.tmp" \
                && mv "$out/$sim.json.tmp" "$out/$sim.json"
            "$repo/scripts/python" "$repo/scripts/compact.py" "$dir/$sim.h5" "$out/$sim.run.json"
            rm -rf "$one"
            echo "$sim: $state"
            ;;
        done|failed) rm -f "$out/$sim.json" "$out/$sim.run.json" ;;
    esac
done
