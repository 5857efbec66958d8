#!/usr/bin/env bash
# Side-by-side benchmark: dembreak, LIGGGHTS and LAMMPS on dembreak's benchmark oedometer
# (docs/benchmark.md scenes a and b: N = 857 and N = 20000 spheres of 2 mm), one core each,
# run alternately (rounds of dembreak, LIGGGHTS, LAMMPS), median over rounds.
#
# usage: scripts/bench-peers.sh [--n 857|20000|both] [--rounds R] [--quick] [--out DIR]
#                               [--no-install] [--no-build] [--note TEXT]
#   --n        scene size(s), default both (env BENCH_N)
#   --rounds   rounds per N, default 3 (env BENCH_ROUNDS)
#   --quick    smoke run: short warm-up and timed phases (857: 500 + 2000 steps,
#              20000: 100 + 200), 1 round unless --rounds is given; the 5 % stress check then
#              compares early, low stresses (env BENCH_QUICK=1)
#   --out      results directory, default results/bench-peers (env BENCH_OUT)
#   --no-install / --no-build   skip apt-get / cargo build
#   --note     a line added to the table's notes (env BENCH_NOTE)
# Writes OUT/table.md (markdown table + notes), OUT/raw.json (every run, medians, metadata) and
# the logs of every run under target/bench-peers/ (env BENCH_WORK). Exit status 3 if a stress
# check fails.
set -euo pipefail

die() { echo "bench-peers.sh: error: $*" >&2; exit 1; }
say() { echo "bench-peers.sh: $*" >&2; }

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
command_line="scripts/bench-peers.sh"
for a in "$@"; do command_line+=" $(printf '%q' "$a")"; done

ns=${BENCH_N:-both}
rounds=${BENCH_ROUNDS:-}
quick=${BENCH_QUICK:-0}
out=${BENCH_OUT:-results/bench-peers}
work=${BENCH_WORK:-target/bench-peers}
note=${BENCH_NOTE:-}
install=1
build=1
while [ $# -gt 0 ]; do
    case "$1" in
        --n) [ $# -ge 2 ] || die "--n needs a value"; ns=$2; shift 2 ;;
        --rounds) [ $# -ge 2 ] || die "--rounds needs a value"; rounds=$2; shift 2 ;;
        --quick) quick=1; shift ;;
        --out) [ $# -ge 2 ] || die "--out needs a value"; out=$2; shift 2 ;;
        --no-install) install=0; shift ;;
        --no-build) build=0; shift ;;
        --note) [ $# -ge 2 ] || die "--note needs a value"; note=$2; shift 2 ;;
        -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        *) die "unknown option '$1' (see --help)" ;;
    esac
done
case "$ns" in
    both|all) ns="857 20000" ;;
    857|20000) ;;
    857,20000|"857 20000") ns="857 20000" ;;
    *) die "--n must be 857, 20000 or both (got '$ns')" ;;
esac
if [ -z "$rounds" ]; then
    if [ "$quick" = 1 ]; then rounds=1; else rounds=3; fi
fi
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || die "--rounds must be a positive integer (got '$rounds')"
scripts/python -c 'import numpy' 2>/dev/null || die "the project Python with numpy is needed: bash scripts/setup.sh"

# ---------------------------------------------------------------- 1. peer codes and dembreak
if [ "$install" = 1 ]; then
    missing=()
    command -v lmp >/dev/null || missing+=(lammps)
    command -v liggghts >/dev/null || missing+=(liggghts)
    if [ ${#missing[@]} -gt 0 ]; then
        [ "$(id -u)" = 0 ] || die "${missing[*]} missing and not root: install them with apt-get (Debian packages lammps, liggghts)"
        command -v apt-get >/dev/null || die "${missing[*]} missing and no apt-get on this machine"
        say "installing ${missing[*]} (waits up to 30 min for the dpkg lock if another apt runs)"
        # DPkg::Lock::Timeout waits for a running apt/dpkg instead of failing on its lock.
        if ! apt-get -o DPkg::Lock::Timeout=1800 install -y --no-install-recommends "${missing[@]}"; then
            say "apt-get install failed; trying apt-get update first"
            apt-get -o DPkg::Lock::Timeout=1800 update
            apt-get -o DPkg::Lock::Timeout=1800 install -y --no-install-recommends "${missing[@]}" \
                || die "apt-get install ${missing[*]} failed"
        fi
    fi
fi
command -v lmp >/dev/null || die "LAMMPS (lmp) not found: apt-get install -y --no-install-recommends lammps"
command -v liggghts >/dev/null || die "LIGGGHTS not found: apt-get install -y --no-install-recommends liggghts"
lmp_help=$(lmp -h 2>/dev/null || true)
grep -qw GRANULAR <<< "$lmp_help" || die "this LAMMPS lacks the GRANULAR package (lmp -h)"
if [ "$build" = 1 ]; then
    command -v cargo >/dev/null || die "cargo not found (install Rust, or pass --no-build with a built target/release/dembreak)"
    say "building dembreak (cargo build --release)"
    cargo build --release >&2 || die "cargo build --release failed"
fi
dembreak=$root/target/release/dembreak
[ -x "$dembreak" ] || die "$dembreak not found: run cargo build --release"

# ---------------------------------------------------------------- 2. peer inputs
mkdir -p "$work" "$out"
work=$(cd "$work" && pwd)
packings=$root/data/packings
for n in $ns; do
    scripts/python scripts/peers/make_inputs.py "$n" "$work" "$packings" >&2 \
        || die "make_inputs.py $n failed"
done
cp scripts/peers/oedometer.lmp scripts/peers/oedometer.lig "$work/"

# LAMMPS' sphere-wall modulus convention, measured on one contact (see oedometer.lmp).
(cd "$work" && lmp -in "$root/scripts/peers/wallcheck.lmp" -log none > wallcheck.log 2>&1) \
    || die "LAMMPS single-contact check failed: see $work/wallcheck.log"
wallfac=$(scripts/python scripts/peers/bench_tool.py wallfac "$work/wallcheck.log")
say "LAMMPS sphere-wall modulus factor (vs E/(2(1-nu^2))): $wallfac"

# ---------------------------------------------------------------- 3. metadata
first_line() { head -n 1 | tr -d '\r'; }
lammps_version=$(grep -m1 -o '[0-9]\{1,2\} [A-Z][a-z]* 20[0-9][0-9][^)]*' <<< "$lmp_help" | first_line || true)
liggghts_version=$(echo "" | liggghts -log none 2>&1 | grep -m1 -o 'LIGGGHTS-PUBLIC [0-9.]*' | first_line || true)
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain -- src Cargo.toml Cargo.lock 2>/dev/null | head -n 1)
dembreak_version="$("$dembreak" --version 2>/dev/null | awk '{print $2}' | first_line || true) (git $commit${dirty:+, src modified})"
meta=$work/meta.json
BM_DATE=$(date -u '+%Y-%m-%d %H:%M UTC') BM_NPROC=$(nproc) \
BM_CPU=$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //' || echo unknown) \
BM_LOAD=$(cut -d' ' -f1-3 /proc/loadavg) BM_DEMBREAK=$dembreak_version \
BM_RUSTC=$(rustc --version 2>/dev/null || echo "rustc unknown") \
BM_LAMMPS=${lammps_version:-unknown} BM_LAMMPS_DEB=$(dpkg-query -W -f='${Version}' lammps 2>/dev/null || echo none) \
BM_LIGGGHTS=${liggghts_version:-unknown} BM_LIGGGHTS_DEB=$(dpkg-query -W -f='${Version}' liggghts 2>/dev/null || echo none) \
BM_WALLFAC=$wallfac BM_COMMAND=$command_line BM_ROUNDS=$rounds BM_QUICK=$quick BM_NOTE=$note \
scripts/python - "$meta" <<'PY'
import json, os, sys
e = os.environ
json.dump({
    "date": e["BM_DATE"], "nproc": e["BM_NPROC"], "cpu_model": e["BM_CPU"],
    "load_start": e["BM_LOAD"], "dembreak_version": e["BM_DEMBREAK"], "rustc": e["BM_RUSTC"],
    "lammps_version": e["BM_LAMMPS"], "lammps_deb": e["BM_LAMMPS_DEB"],
    "liggghts_version": e["BM_LIGGGHTS"], "liggghts_deb": e["BM_LIGGGHTS_DEB"],
    "lammps_wallfac": float(e["BM_WALLFAC"]), "command": e["BM_COMMAND"],
    "rounds": int(e["BM_ROUNDS"]), "quick": e["BM_QUICK"] == "1", "note": e["BM_NOTE"],
}, open(sys.argv[1], "w"), indent=1)
PY

# ---------------------------------------------------------------- 4. runs
export OMP_NUM_THREADS=1
raw=$work/raw.jsonl
: > "$raw"
TIMEFORMAT='%R %U %S'

steps_of() {  # N -> "warmup timed"
    if [ "$quick" = 1 ]; then
        case "$1" in 857) echo "500 2000" ;; 20000) echo "100 200" ;; esac
    else
        case "$1" in 857) echo "5000 50000" ;; 20000) echo "5000 5000" ;; esac
    fi
}

run_one() {  # code N round
    local code=$1 n=$2 r=$3 nwarm nmeas log tf rc
    read -r nwarm nmeas <<< "$(steps_of "$n")"
    local Rc ZTOP
    Rc=$(sed -n 's/^Rc=//p' "$work/oedo$n.env")
    ZTOP=$(sed -n 's/^ZTOP=//p' "$work/oedo$n.env")
    [[ -n "$Rc" && -n "$ZTOP" ]] || die "$work/oedo$n.env lacks Rc or ZTOP (rerun make_inputs.py)"
    log=$work/${code}_${n}_r$r.log
    tf=$work/${code}_${n}_r$r.time
    say "round $r/$rounds, N = $n: $code ($nwarm warm-up + $nmeas timed steps)"
    rc=0
    case "$code" in
        dembreak)
            local scene=a; [ "$n" = 20000 ] && scene=b
            { time "$dembreak" bench --scene "$scene" --json --threads-list 1 --no-profile \
                --warmup "$nwarm" --steps "$nmeas" > "$log" 2>&1 ; } 2> "$tf" || rc=$?
            ;;
        liggghts)
            (cd "$work" && { time liggghts -in oedometer.lig -log none -var data "oedo$n.ligdata" \
                -var stl "plate$n.stl" -var Rc "$Rc" -var ztop "$ZTOP" \
                -var nwarm "$nwarm" -var nmeas "$nmeas" > "$log" 2>&1 ; } 2> "$tf") || rc=$?
            ;;
        lammps)
            (cd "$work" && { time lmp -in oedometer.lmp -log none -var data "oedo$n.lmpdata" \
                -var Rc "$Rc" -var ztop "$ZTOP" -var nwarm "$nwarm" -var nmeas "$nmeas" \
                -var wallfac "$wallfac" > "$log" 2>&1 ; } 2> "$tf") || rc=$?
            ;;
    esac
    [ "$rc" = 0 ] || { tail -n 20 "$log" >&2; die "$code N = $n round $r exited with status $rc (log: $log)"; }
    scripts/python scripts/peers/bench_tool.py parse "$code" "$n" "$r" "$log" "$tf" >> "$raw" \
        || die "could not read the result of $code N = $n round $r (log: $log)"
    scripts/python -c 'import json,sys; r=json.loads(open(sys.argv[1]).read().splitlines()[-1]); print("bench-peers.sh:   %.3e particle-steps/s, end platen stress %.3f MPa" % (r["particle_steps_per_s"], r["end_stress_pa"]/1e6), file=sys.stderr)' "$raw"
}

for n in $ns; do
    for r in $(seq 1 "$rounds"); do
        for code in dembreak liggghts lammps; do
            run_one "$code" "$n" "$r"
        done
    done
done

# ---------------------------------------------------------------- 5. report
BM_LOAD=$(cut -d' ' -f1-3 /proc/loadavg) scripts/python - "$meta" <<'PY'
import json, os, sys
m = json.load(open(sys.argv[1]))
m["load_end"] = os.environ["BM_LOAD"]
json.dump(m, open(sys.argv[1], "w"), indent=1)
PY
status=0
scripts/python scripts/peers/bench_tool.py report "$raw" "$meta" "$out/table.md" "$out/raw.json" || status=$?
[ "$status" = 0 ] || [ "$status" = 3 ] || die "report failed"
say "wrote $out/table.md and $out/raw.json (logs in $work)"
[ "$status" = 0 ] || say "a stress check FAILED (end stresses differ by more than 5 %)"
exit "$status"
