#!/usr/bin/env bash
# Scaling, size-range, thread, feature and memory benchmarks of `dembreak bench`
# (docs/benchmark.md). Writes results/bench-scaling/{scaling,sizes,features,memory}.{txt,json}.
# Usage: scripts/bench-scaling.sh [OUT_DIR]   (build first: cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/bench-scaling}
mkdir -p "$out"
bin=target/release/dembreak
run() {
    local name=$1
    shift
    {
        echo "# $(date -u '+%Y-%m-%d %H:%M:%S UTC'), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
        echo "# nice -n 10 $bin bench $* --json-out $out/$name.json"
        nice -n 10 "$bin" bench "$@" --json-out "$out/$name.json" 2>&1
        echo "# done $(date -u '+%H:%M:%S UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg)"
    } | tee "$out/$name.txt"
}
run scaling --scene scaling --threads-list 1 --rounds 3
run sizes --scene sizes --threads-list 1,2 --rounds 3 --steps 2000
run features --features --scene a --rounds 3
run memory --memory --scene n1e3,n1e4,n1e5,n3e5,b,c,d
