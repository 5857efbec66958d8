#!/usr/bin/env bash
# The campaign on a real Slurm (Debian's slurm-wlm 22.05 and munge, installed if missing):
# starts a one-node cluster on localhost (munged, slurmctld, slurmd; a generated slurm.conf in
# a temporary folder), then
#   1. runs tests/data/tiny-campaign.yaml locally, and as a job array of `dembreak slurm`;
#      the results must be bitwise equal (scripts/compare_runs.py);
#   2. submits the same campaign with 0.05 MPa stages (30 instead of 3, so that a task is
#      still running for about a second after its 1 MPa snapshot whatever the release model
#      or the machine's speed) into a fresh folder, kills one array task mid-run (at its 1 MPa
#      snapshot, 20 of its 30 stages done) with scancel, checks that `dembreak status` calls
#      it interrupted, resubmits that task alone, and compares with a local run of it.
# Stops the daemons it started (by their process ids) at the end.
#
# Usage: bash scripts/slurm-check.sh   (env DEMBREAK_BIN: the dembreak to test, default
# target/release/dembreak, built if missing). Exit status: 0 passed, 1 failed, 3 cannot run
# here (not root, no apt, or the daemons do not start): the reason is printed.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
cannot() { echo "slurm-check: CANNOT RUN: $*"; exit 3; }
say() { echo "slurm-check: $*"; }

[ "$(id -u)" -eq 0 ] || cannot "needs root to install and start munge and Slurm"
if ! dpkg -s slurm-wlm munge >/dev/null 2>&1; then
  command -v apt-get >/dev/null || cannot "no apt-get to install slurm-wlm and munge"
  say "installing slurm-wlm and munge"
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      --no-install-recommends slurm-wlm munge >/dev/null; } || cannot "apt-get install slurm-wlm munge failed"
fi
[ -x "$ROOT/scripts/python" ] && "$ROOT/scripts/python" -c "import h5py" 2>/dev/null \
  || { echo "slurm-check: FAILED: no project Python with h5py: run bash scripts/setup.sh"; exit 1; }

BIN=${DEMBREAK_BIN:-$ROOT/target/release/dembreak}
if [ ! -x "$BIN" ]; then
  say "building $BIN"
  cargo build --release -q
fi
W=$(mktemp -d -t dembreak-slurm.XXXXXX)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap cleanup EXIT

# munge: a key, its folders, the daemon (unless one already answers).
if ! (munge -n | unmunge) >/dev/null 2>&1; then
  mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge
  if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge
  chmod 400 /etc/munge/munge.key
  runuser -u munge -- /usr/sbin/munged --foreground >"$W/munged.log" 2>&1 &
  PIDS+=($!)
  for _ in $(seq 50); do (munge -n | unmunge) >/dev/null 2>&1 && break; sleep 0.2; done
  (munge -n | unmunge) >/dev/null 2>&1 || cannot "munged does not start: $(tail -3 "$W/munged.log")"
fi

# slurm.conf for one node (this machine), in the temporary folder.
host=$(hostname -s)
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 * 8 / 10 ))
mkdir -p "$W/state" "$W/spool"
cat >"$W/slurm.conf" <<EOF
ClusterName=dembreak-check
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldLogFile=$W/slurmctld.log
SlurmdLogFile=$W/slurmd.log
SlurmctldPort=${SLURM_CHECK_PORT:-6817}
SlurmdPort=$(( ${SLURM_CHECK_PORT:-6817} + 1 ))
KillWait=5
MaxArraySize=1000
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=check Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$W/slurm.conf
slurmctld -D >"$W/slurmctld.out" 2>&1 &
PIDS+=($!)
sleep 1
slurmd -D >"$W/slurmd.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 60); do
  sinfo -h -o %T 2>/dev/null | grep -qx idle && break
  sleep 0.5
done
sinfo -h -o %T 2>/dev/null | grep -qx idle \
  || cannot "the node does not come up: $(tail -2 "$W/slurmctld.log" "$W/slurmd.log" 2>/dev/null | tr '\n' ' ')"
say "one-node Slurm up: $(sinfo -h -o '%P %D %c %T' | head -1) (sinfo: partition nodes cpus state); $(sinfo --version)"

CAMPAIGN=$ROOT/tests/data/tiny-campaign.yaml
fail() { echo "slurm-check: FAILED: $*"; exit 1; }

t0=$(date +%s)
"$BIN" run "$CAMPAIGN" --out "$W/local" --threads 1 --log >"$W/local.log" 2>&1 || fail "local run: $(tail -3 "$W/local.log")"
say "local run: $(tail -1 "$W/local.log") ($(( $(date +%s) - t0 )) s)"
sims=$(grep -c '"file"' "$W/local/manifest.json")

# 1. The whole array.
"$BIN" slurm "$CAMPAIGN" --out "$W/array" --cpus-per-task 1 --time 10:00 --mem 1000M | sed 's/^/  /'
t0=$(date +%s)
sbatch --wait "$W/array/tiny.sbatch" || fail "sbatch --wait: $(cat "$W"/array/slurm-logs/* | tail -5)"
say "job array finished ($(( $(date +%s) - t0 )) s)"
"$BIN" status "$W/array" | sed 's/^/  /'
"$BIN" summary "$W/array" >"$W/summary.txt" 2>&1 || fail "dembreak summary on the array's folder: $(tail -3 "$W/summary.txt")"
say "dembreak summary on the array's folder: $(wc -l <"$W/summary.txt") lines"
"$ROOT/scripts/python" "$ROOT/scripts/compare_runs.py" "$W/local" "$W/array" | sed 's/^/  /'
[ "${PIPESTATUS[0]}" -eq 0 ] || fail "the job array's results differ from the local run"

# 2. Kill one array task mid-run, resubmit it. The campaign with 0.05 MPa stages: after the
# 1 MPa snapshot ten stages remain, so the task is surely still running when scancel comes.
LONG=$W/tiny-long.yaml
sed 's/^    stress_increment: 0.5e6$/    stress_increment: 0.05e6/' "$CAMPAIGN" >"$LONG"
grep -q "stress_increment: 0.05e6" "$LONG" || fail "could not make the 0.05 MPa-stage campaign from $CAMPAIGN"
"$BIN" run "$LONG" --out "$W/local-long" --threads 1 --log >"$W/local-long.log" 2>&1 || fail "local run of $LONG: $(tail -3 "$W/local-long.log")"
"$BIN" slurm "$LONG" --out "$W/killed" --cpus-per-task 1 --time 10:00 >/dev/null
job=$(sbatch --parsable "$W/killed/tiny.sbatch")
victim=2
name=$(sed -n "$(( victim + 2 ))p" < <("$BIN" validate "$LONG") | awk '{print $1}')
# Mid-run: once its 1 MPa snapshot is written (20 of its 30 stages done, checkpoint saved).
mid=$W/killed/$name.h5.d/snap-0001.h5
for _ in $(seq 1200); do
  [ -e "$mid" ] && break
  sleep 0.1
done
[ -e "$mid" ] || fail "task $victim ($name) never reached its 1 MPa snapshot"
scancel "${job}_${victim}"
say "scancel ${job}_${victim} ($name) after its 1 MPa snapshot"
for _ in $(seq 300); do
  [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break
  sleep 0.2
done
[ -z "$(squeue -h -j "$job" 2>/dev/null)" ] || fail "job $job does not end"
line=$("$BIN" status "$W/killed" | grep "^$name ")
say "after scancel: $line"
case "$line" in
  *interrupted*) ;;
  *) fail "$name should be interrupted after scancel (it ended first: its last ten stages took less than the scancel)" ;;
esac
t0=$(date +%s)
sbatch --wait --array="$victim" "$W/killed/tiny.sbatch" || fail "resubmitted task $victim failed"
say "task $victim resubmitted and finished ($(( $(date +%s) - t0 )) s)"
grep -h "$name: resumed from checkpoint" "$W"/killed/slurm-logs/* | sed 's/^/  /' || fail "task $victim did not resume from its checkpoint"
"$BIN" status "$W/killed" | sed 's/^/  /'
"$ROOT/scripts/python" "$ROOT/scripts/compare_runs.py" "$W/local-long" "$W/killed" | sed 's/^/  /'
[ "${PIPESTATUS[0]}" -eq 0 ] || fail "the resumed array's results differ from the local run"
say "PASSED: $sims simulations as a Slurm job array, and with task $victim killed and resubmitted, bitwise equal to the local run"
rm -rf "$W"
