#!/usr/bin/env bash
# The cluster test (ctest label `cluster`; docs/CLUSTER.md): a real single-node Slurm (Debian's
# slurm-wlm 22.05 with munge), started under a temporary folder for this test only, drives the
# shipped examples/cluster/slurm_sweep.sh, unchanged, through
#   A. `submit` of a small sweep (2 alpha x 2 mu x 2 seeds) as an array of 3 shards plus the
#      dependent collect job: its tables and figures equal those of the same sweep run locally;
#   B. a shard time limit shorter than its cases: Slurm kills the shards (state TIMEOUT), the
#      cases write checkpoints; the resubmitted array resumes them and the tables equal the local
#      run's;
#   C. `scancel` of one running array task: none of its processes (the sweep, its `sedpack run`)
#      survives, the case it was running holds a checkpoint and no summary.json, the other tasks
#      go on, and the resubmitted array completes the tables, equal to the local run's.
# "Equal": results.csv and results_mean.csv byte for byte once the wall-clock columns
# (wall_seconds, wall_seconds_mean, wall_seconds_sem: the machine's speed, not a result) are
# dropped; the figures (PNG, SVG) byte for byte.
#
# Usage: slurm_sweep_test.sh SEDPACK_BINARY REPO_ROOT
# Exit 0: passed; 1: failed; 77: skipped (the reason is printed: not root, slurm-wlm or munge not
# installed, or the daemons did not start). SEDPACK_KEEP_SLURM=1 keeps the temporary folder.
set -uo pipefail

SKIP=77
say() { echo "cluster test: $*"; }
skip() {
  say "SKIPPED: $*"
  exit "$SKIP"
}
fail() {
  say "FAILED: $*"
  exit 1
}

[ $# -eq 2 ] || {
  echo "usage: $0 SEDPACK_BINARY REPO_ROOT" >&2
  exit 2
}
sedpack=$(readlink -f "$1")
root=$(readlink -f "$2")
script="$root/examples/cluster/slurm_sweep.sh"
[ -x "$sedpack" ] || fail "no sedpack binary at $1"
[ -f "$script" ] || fail "no $script"

[ "$(id -u)" -eq 0 ] || skip "slurmd must run as root to start jobs, and this is uid $(id -u)"
for c in munged slurmctld slurmd sbatch squeue scancel scontrol sinfo; do
  command -v "$c" >/dev/null ||
    skip "'$c' not found: install Debian's slurm-wlm and munge (scripts/install-deps.sh does)"
done

# Everything under one folder in /tmp (short: a unix socket path has at most 107 characters).
T=$(mktemp -d /tmp/sedpack-slurm.XXXXXX)
chmod 755 "$T"
export SLURM_CONF="$T/slurm.conf"

dump_logs() {
  for f in "$T"/log/* "$T"/munge/log; do
    [ -f "$f" ] || continue
    echo "----- $f (last lines)"
    tail -n 15 "$f"
  done
}

cleanup() {
  local rc=$?
  trap - EXIT
  if [ -f "$T/slurmctld.pid" ]; then
    scancel --quiet --full --user=root 2>/dev/null
    for _ in $(seq 40); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.5
    done
    scontrol shutdown >/dev/null 2>&1
  fi
  for pidfile in "$T/slurmd.pid" "$T/slurmctld.pid" "$T/munge/pid"; do
    [ -f "$pidfile" ] || continue
    local pid
    pid=$(cat "$pidfile" 2>/dev/null)
    [ -n "$pid" ] || continue
    [ "$pidfile" = "$T/munge/pid" ] && kill "$pid" 2>/dev/null
    for _ in $(seq 20); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.5
    done
    kill -9 "$pid" 2>/dev/null
  done
  # Anything of this test still alive (a case, a step daemon): every one runs in or on $T.
  local left
  left=$(pgrep -f "$T/" || true)
  if [ -n "$left" ]; then
    say "killing leftover processes: $left"
    kill -9 $left 2>/dev/null
    [ "$rc" -eq 0 ] && rc=1
  fi
  if [ "$rc" -ne 0 ] && [ "$rc" -ne "$SKIP" ]; then dump_logs; fi
  if [ "${SEDPACK_KEEP_SLURM:-0}" = "1" ]; then
    say "kept $T"
  else
    rm -rf "$T"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 1' INT TERM HUP

# ---------------------------------------------------------------------------------------------
# The cluster: munged, slurmctld and slurmd for this host, on two free ports.
# ---------------------------------------------------------------------------------------------
mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/log" "$T/work"
chmod 700 "$T/munge"
head -c 1024 /dev/urandom >"$T/munge/munge.key"
chmod 400 "$T/munge/munge.key"
munged --force --key-file="$T/munge/munge.key" --socket="$T/munge/sock" \
  --pid-file="$T/munge/pid" --log-file="$T/munge/log" --seed-file="$T/munge/seed" ||
  skip "munged did not start: $(tail -n 3 "$T/munge/log" 2>/dev/null)"

port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
ports=()
for p in $(shuf -i 20000-60000 -n 50); do
  port_free "$p" && ports+=("$p")
  [ ${#ports[@]} -eq 2 ] && break
done
[ ${#ports[@]} -eq 2 ] || skip "no two free TCP ports found"

host=$(hostname -s)
cores=$(nproc)
cat >"$SLURM_CONF" <<EOF
ClusterName=sedpacktest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=${ports[0]}
SlurmdPort=${ports[1]}
AuthType=auth/munge
AuthInfo=socket=$T/munge/sock
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
# No cgroups in a container: processes tracked by parentage, no binding to cores.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
SwitchType=switch/none
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
ReturnToService=2
# SIGTERM at the time limit or on scancel, SIGKILL 10 s later.
KillWait=10
# Ended jobs stay visible to scontrol for 10 min (their state: COMPLETED, TIMEOUT...).
MinJobAge=600
SlurmctldDebug=info
SlurmdDebug=info
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cores State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF" || skip "slurmctld did not start: $(tail -n 3 "$T/log/slurmctld.log")"
slurmd -f "$SLURM_CONF" || skip "slurmd did not start: $(tail -n 3 "$T/log/slurmd.log")"
state=""
for _ in $(seq 60); do
  state=$(sinfo -h -o %T 2>/dev/null)
  [ "$state" = "idle" ] && break
  sleep 0.5
done
[ "$state" = "idle" ] || skip "the node did not come up (sinfo: '$state'): $(tail -n 3 "$T/log/slurmd.log")"
say "Slurm $(sinfo -V | awk '{print $2}') up: node $host, $cores CPUs, in $T"

# ---------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------

# Waits until no job is queued or running (limit: $1 s).
wait_queue_empty() {
  local limit=$1 t0=$SECONDS
  while [ -n "$(squeue -h -o %i)" ]; do
    [ $((SECONDS - t0)) -lt "$limit" ] || fail "jobs still queued after ${limit} s: $(squeue -h)"
    sleep 1
  done
}

# The job states of an array (one per task), e.g. "COMPLETED COMPLETED TIMEOUT".
array_states() {
  scontrol -o show job "$1" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort | tr '\n' ' '
}

# Submits through the shipped script from $T/work; sets array_id.
submit() {
  local out
  out=$(cd "$T/work" && SEDPACK="$sedpack" "$script" submit "$@") || fail "submit failed: $out"
  say "$out"
  array_id=$(sed -n 's/^submitted array job \([0-9]*\) .*/\1/p' <<<"$out")
  [ -n "$array_id" ] || fail "no array job id in: $out"
}

# A table without its wall-clock columns.
strip_wall() {
  /usr/bin/python3 - "$1" <<'EOF'
import csv, sys
rows = list(csv.reader(open(sys.argv[1], newline="")))
keep = [i for i, name in enumerate(rows[0]) if not name.startswith("wall_seconds")]
w = csv.writer(sys.stdout, lineterminator="\n")
for r in rows:
    w.writerow([r[i] for i in keep])
EOF
}

# The tables and figures of sweep folder $2 equal those of the local reference $1.
same_results() {
  local ref=$1 got=$2 f n=0
  for f in results.csv results_mean.csv; do
    [ -f "$got/$f" ] || fail "$got/$f missing"
    cmp -s <(strip_wall "$ref/$f") <(strip_wall "$got/$f") ||
      fail "$got/$f differs from the local run's: $(diff <(strip_wall "$ref/$f") <(strip_wall "$got/$f") | head -n 6)"
  done
  for f in "$ref"/*.png "$ref"/*.svg; do
    [ -f "$f" ] || continue
    n=$((n + 1))
    cmp -s "$f" "$got/$(basename "$f")" || fail "$got/$(basename "$f") differs from the local run's"
  done
  [ "$n" -gt 0 ] || fail "the local run $ref drew no figures"
  say "$(basename "$got"): results.csv, results_mean.csv and $n figures equal the local run's"
}

# The pids of every process of array task $1_$2 (its environment names the job and the task).
task_pids() {
  local p env
  for p in $(pgrep -f "$sedpack"); do
    env=$(tr '\0' '\n' 2>/dev/null <"/proc/$p/environ") || continue
    grep -qx "SLURM_ARRAY_JOB_ID=$1" <<<"$env" && grep -qx "SLURM_ARRAY_TASK_ID=$2" <<<"$env" &&
      echo "$p"
  done
}

# ---------------------------------------------------------------------------------------------
# The sweeps: 60 grains in a narrow box, one thread a case.
# ---------------------------------------------------------------------------------------------
cat >"$T/base.toml" <<'EOF'
[domain]
width = 0.015
height = 0.04
[particles]
count = 60
equivalent_radius = 0.002
aspect_ratio = 0.6
[contact]
friction = 0.0
[fluid]
viscosity = 0.1
[run]
threads = 1
[output]
frame_interval = 0.0
EOF
# Tiny: 8 cases of 60000 steps (a few seconds each).
cat >"$T/tiny.toml" <<'EOF'
base = "base.toml"
[grid]
"particles.aspect_ratio" = [0.6, 1.0]
"contact.friction" = [0.0, 1000.0]
"run.seed" = [1, 2]
[set]
"run.max_steps" = 60000
EOF
# Long: 4 cases of 1.2e6 steps (about a minute each on one core of the machine the test was
# written on), never stopped early by the settling test, so that a shard of two cases outlasts a
# one-minute time limit (Slurm enforces limits in whole minutes, checked every 30 s or so).
cat >"$T/long.toml" <<'EOF'
base = "base.toml"
[grid]
"run.seed" = [1, 2, 3, 4]
[set]
"run.max_steps" = 1200000
"run.settle_time" = 1000.0
EOF

say "local reference runs (no Slurm)"
"$sedpack" sweep "$T/tiny.toml" --out "$T/local_tiny" --jobs "$cores" --quiet ||
  fail "local tiny sweep failed"
t0=$SECONDS
"$sedpack" sweep "$T/long.toml" --out "$T/local_long" --jobs "$cores" --quiet ||
  fail "local long sweep failed"
say "local long sweep: $((SECONDS - t0)) s with $cores jobs"

# ---------------------------------------------------------------------------------------------
# A. An array of 3 shards and the collect job.
# ---------------------------------------------------------------------------------------------
say "A: submit, 3 shards + collect"
N=3 CPUS=1 TIME=10 submit "$T/tiny.toml" "$T/a"
wait_queue_empty 600
states=$(array_states "$array_id")
[ "$states" = "COMPLETED COMPLETED COMPLETED " ] || fail "A: array tasks ended as: $states"
same_results "$T/local_tiny" "$T/a"

# ---------------------------------------------------------------------------------------------
# B. A one-minute time limit, shorter than a shard's two cases; then the same array again.
# ---------------------------------------------------------------------------------------------
say "B: submit with a 1 min time limit (shards of two ~1 min cases)"
N=2 CPUS=1 TIME=1 submit "$T/long.toml" "$T/b"
wait_queue_empty 600
states=$(array_states "$array_id")
grep -q TIMEOUT <<<"$states" || fail "B: no shard hit its time limit (states: $states); the cases are too short for this machine"
interrupted=0
for d in "$T"/b/run.seed=*; do
  [ -f "$d/checkpoint.bin" ] && [ ! -f "$d/summary.json" ] && interrupted=$((interrupted + 1))
done
[ "$interrupted" -gt 0 ] || fail "B: the time limit left no interrupted case (checkpoint, no summary)"
say "B: shards ended as: $states; $interrupted cases interrupted with a checkpoint"
say "B: resubmit, no time limit"
N=2 CPUS=1 TIME=30 submit "$T/long.toml" "$T/b"
wait_queue_empty 900
states=$(array_states "$array_id")
[ "$states" = "COMPLETED COMPLETED " ] || fail "B: resubmitted tasks ended as: $states"
grep -q "resume" "$T"/b/run.seed=*/run.log || fail "B: no case was resumed from its checkpoint"
same_results "$T/local_long" "$T/b"

# ---------------------------------------------------------------------------------------------
# C. scancel of one running array task.
# ---------------------------------------------------------------------------------------------
say "C: submit, then scancel task 0 while it runs a case"
N=3 CPUS=1 TIME=10 submit "$T/tiny.toml" "$T/c"
# The case found running is stopped (SIGSTOP) until the cancel's SIGTERM is pending, so that it
# cannot finish between being found and being cancelled (a tiny case takes seconds, and on a
# loaded machine scancel can take longer than the rest of it). Slurm resumes it with SIGCONT
# before its SIGTERM; the kill -CONT below does the same for a Slurm that does not.
victim="" t0=$SECONDS
while [ -z "$victim" ]; do
  for p in $(task_pids "$array_id" 0); do
    grep -qz '^run$' "/proc/$p/cmdline" 2>/dev/null && kill -STOP "$p" 2>/dev/null && victim=$p && break
  done
  [ $((SECONDS - t0)) -lt 120 ] || fail "C: task 0 never started a case"
  [ -n "$victim" ] || sleep 0.1
done
case_dir=$(tr '\0' '\n' <"/proc/$victim/cmdline" | sed -n '/^--out$\|^--resume$/{n;p}' | head -n 1)
pids=$(task_pids "$array_id" 0)
scancel "${array_id}_0" || fail "C: scancel failed"
sleep 3
kill -CONT "$victim" 2>/dev/null || true
t0=$SECONDS
while [ -n "$(squeue -h -j "${array_id}_0" -o %i 2>/dev/null)" ]; do
  [ $((SECONDS - t0)) -lt 60 ] || fail "C: task 0 still in the queue 60 s after scancel"
  sleep 0.2
done
sleep 1
for p in $pids; do
  kill -0 "$p" 2>/dev/null && fail "C: process $p of the cancelled task is still alive: $(tr '\0' ' ' <"/proc/$p/cmdline")"
done
[ -z "$(task_pids "$array_id" 0)" ] || fail "C: processes of the cancelled task remain"
[ -f "$case_dir/checkpoint.bin" ] || fail "C: the cancelled case $case_dir has no checkpoint"
[ ! -f "$case_dir/summary.json" ] || fail "C: the cancelled case $case_dir has a summary.json (it finished before the cancel: make the tiny cases longer)"
say "C: task 0 ($(wc -w <<<"$pids") processes) gone; $(basename "$case_dir") holds a checkpoint and no summary"
wait_queue_empty 600
states=$(array_states "$array_id")
[ "$(grep -o COMPLETED <<<"$states" | wc -l)" -eq 2 ] || fail "C: the other tasks ended as: $states"
say "C: resubmit"
N=3 CPUS=1 TIME=10 submit "$T/tiny.toml" "$T/c"
wait_queue_empty 600
same_results "$T/local_tiny" "$T/c"

say "passed"
