#!/usr/bin/env bash
# docs/slurm-sweep.sh on a real single-node Slurm (slurmctld, slurmd and munge from Debian's
# packages): a sweep as a job array of shards, one task requeued while it runs, then the merge,
# which must be byte-identical to one unsharded run of the same sweep.
#
#   .ci/slurm-test.sh [CAUDAL_BINARY]     (as root; .ci/run calls it after the tests)
#
# It replaces /etc/slurm/slurm.conf and stops any running munged, slurmctld and slurmd: it
# runs only under CI=true or with CAUDAL_SLURM_TEST_OWNS_MACHINE=1, on a machine whose Slurm
# is its to replace.
set -euo pipefail
if [ "${CI:-}" != "true" ] && [ "${CAUDAL_SLURM_TEST_OWNS_MACHINE:-}" != "1" ]; then
    echo "slurm-test: refusing to run: it replaces /etc/slurm/slurm.conf and stops the machine's" \
        "munged, slurmctld and slurmd. Run it under CI=true, or set" \
        "CAUDAL_SLURM_TEST_OWNS_MACHINE=1 on a machine whose Slurm it may replace." >&2
    exit 2
fi
cd "$(dirname "$0")/.."
root=$(pwd)
bin=$(realpath "${1:-target/debug/caudal}")
[ -x "$bin" ] || { echo "slurm-test: no caudal binary at $bin" >&2; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        slurmctld slurmd slurm-client munge
fi

work=$(mktemp -d)
host=$(hostname -s)
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
cat > /etc/slurm/slurm.conf <<EOF
ClusterName=caudal-ci
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
JobRequeue=1
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SchedulerType=sched/backfill
SchedulerParameters=defer_batch
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

stop_daemons() {
    for p in /run/slurmd.pid /run/slurmctld.pid; do
        [ -f "$p" ] && kill "$(cat "$p")" 2>/dev/null || true
    done
    pkill -x munged 2>/dev/null || true
}
fail() {
    echo "slurm-test: $*" >&2
    for f in "$work"/*.log "$work"/logs/*; do
        [ -f "$f" ] && { echo "--- $f" >&2; tail -n 40 "$f" >&2; }
    done
    stop_daemons
    exit 1
}
trap stop_daemons EXIT

[ -s /etc/munge/munge.key ] || /usr/sbin/mungekey --create --force 2>/dev/null \
    || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null
chmod 400 /etc/munge/munge.key
munged --force
slurmctld
slurmd
for _ in $(seq 60); do
    sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)' && break
    sleep 1
done
sinfo -h -o %T | grep -qE '^(idle|mixed|allocated)' || fail "the node never came up"

# A sweep big enough that a shard takes a few seconds, in chunks of a fraction of a second.
mkdir -p "$work/run/logs" "$work/run/results" "$work/bin"
ln -s "$bin" "$work/bin/caudal"
cat > "$work/run/slurm.toml" <<'EOF'
format = "caudal-sweep/1"
name = "slurm"
design = "builtin:mcmastercarp"
mode = "planar"
duration_s = 400.0
dt_s = 0.002
hold = "span"

[[axis]]
key = "caudal_fin.aspect_ratio"
from = 3.0
to = 10.0
steps = 16

[[axis]]
key = "caudal_fin.sweep_le_deg"
from = 0.0
to = 50.0
steps = 15
EOF
cd "$work/run"
export PATH="$work/bin:$PATH"
caudal sweep slurm.toml --backend cpu --out whole 2>/dev/null
# Small chunks, so the requeued task has finished chunks to resume from.
sed "s/--resume/--resume --chunk 4 --backend cpu/; s/--backend auto //" \
    "$root/docs/slurm-sweep.sh" > slurm-sweep.sh
grep -q -- "--resume --chunk 4" slurm-sweep.sh || fail "docs/slurm-sweep.sh no longer passes --resume"
job=$(sbatch --parsable --array=0-2 --cpus-per-task=1 slurm-sweep.sh slurm.toml 3)
echo "slurm-test: array job $job submitted"

# Requeue task 1 once it has finished a chunk and before it finishes.
work1="results/.slurm-shard-1-of-3.sweep-work"
for _ in $(seq 600); do
    done1=$(sed -n 's/.*"done": *\([0-9]*\).*/\1/p' "$work1/checkpoint.json" 2>/dev/null || true)
    [ "${done1:-0}" -ge 1 ] && break
    [ -d results/slurm-shard-1-of-3 ] && fail "task 1 finished before it could be requeued"
    sleep 0.1
done
[ "${done1:-0}" -ge 1 ] || fail "task 1 never finished a chunk"
scontrol requeue "${job}_1"
echo "slurm-test: task 1 requeued after $done1 chunk(s)"
# Slurm holds a requeued job back for about two minutes; let it start again at once.
for _ in $(seq 50); do
    squeue -h -j "${job}_1" -o %r 2>/dev/null | grep -q BeginTime && break
    sleep 0.2
done
scontrol update JobId="${job}_1" StartTime=now || true

for _ in $(seq 600); do
    [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break
    sleep 1
done
[ -z "$(squeue -h -j "$job")" ] || fail "the array did not finish in 10 minutes"
for i in 0 1 2; do
    [ -f "results/slurm-shard-$i-of-3/results.csv" ] || fail "shard $i wrote no results"
done
grep -q "resuming after" logs/caudal-"${job}"_1.out || fail "the requeued task did not resume"

caudal merge results/slurm-shard-*-of-3 --out merged 2>/dev/null
cmp merged/results.csv whole/results.csv || fail "the merge differs from the unsharded run"
for f in heatmap_speed.png heatmap_efficiency.png; do
    cmp "merged/$f" "whole/$f" || fail "$f differs from the unsharded run's"
done
python3 - merged/summary.json whole/summary.json <<'EOF' || fail "summary.json differs beyond its timing"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    for k in ("wall_s", "instance_steps_per_s"):
        d.pop(k, None)
sys.exit(a != b)
EOF
echo "slurm-test: 3 shards, task 1 requeued and resumed, merged byte-identical to the unsharded sweep"
