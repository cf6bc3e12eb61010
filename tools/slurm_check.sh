#!/usr/bin/env bash
# The workflow on a real Slurm (issue 15, item 7): starts a one-node Slurm on
# this machine (Debian's slurm-wlm and munge, installed when missing; config
# and state in a temporary folder; the daemons in the background, stopped by
# their PIDs at the end, also on failure), then runs the quick main job
# through experiments/profiles/slurm:
#   1. Ctrl-C (SIGINT to the workflow's process group) once one job runs and
#      another waits: the submitted jobs must be cancelled, none left queued;
#   2. the same command again: it resumes; one job that has been running a
#      few seconds is cancelled with scancel, and must be reported as failed
#      and submitted again, and the workflow must still finish;
# and checks from Slurm's job completion log (jobcomp/filetxt) that every job
# Snakemake submitted ran on this node and completed (the cancelled ones
# excepted), that Slurm's output files stayed out of the folder the workflow
# ran from, and that report.md is the local quick run's apart from wall-clock
# and memory figures. Needs root; 6 min 38 s here on 2 shared cores. ctest label
# `slurm`, outside the quick suite.
#
# Usage: tools/slurm_check.sh [PWSIM_BINARY]   (default build/cli/pwsim)
# Exit 0 when every check holds, else 1 with one line saying which failed.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PY=/usr/bin/python3
PROFILE=$ROOT/experiments/profiles/slurm
PWSIM=$(realpath -m "${1:-$ROOT/build/cli/pwsim}")
export PWSIM # the runs start in other folders

say() { echo "slurm_check: $*"; }
fail() { echo "slurm_check: FAIL: $*" >&2; exit 1; }

[ -x "$PWSIM" ] || fail "no pwsim binary at $PWSIM (build first: tools/setup.sh)"
[ "$(id -u)" -eq 0 ] || fail "needs root (it installs slurm-wlm and munge and starts their daemons)"
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  say "installing slurm-wlm and munge"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi
command -v snakemake >/dev/null || fail "snakemake is not installed (tools/main.sh installs it)"

TMP=$(mktemp -d /tmp/pwsim-slurm.XXXXXX)
chmod 755 "$TMP"
DAEMONS=() # "name:pid", in the order they were started
stop_daemons() {
  local i name pid
  for ((i = ${#DAEMONS[@]} - 1; i >= 0; i--)); do # slurmd, slurmctld, munged
    name=${DAEMONS[i]%%:*} pid=${DAEMONS[i]##*:}
    kill -TERM "$pid" 2>/dev/null || continue
    # slurmd ignores SIGTERM while it cannot reach the controller
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
    kill -0 "$pid" 2>/dev/null && { say "$name (PID $pid) ignored SIGTERM: SIGKILL"; kill -KILL "$pid"; }
    wait "$pid" 2>/dev/null || true
  done
  DAEMONS=()
}
WORKFLOW= # the process group of a workflow still running, killed on failure
cleanup() {
  local status=$?
  if [ -n "$WORKFLOW" ]; then
    kill -KILL -- "-$WORKFLOW" 2>/dev/null || true
    # every job in this private Slurm is ours
    timeout 10 squeue -h -o %i 2>/dev/null | xargs -r timeout 10 scancel 2>/dev/null || true
    for _ in $(seq 20); do [ -z "$(timeout 5 squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.5; done
  fi
  stop_daemons
  if ((status)); then say "kept $TMP (logs, Slurm's state and the runs)"; else rm -rf "$TMP"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM
T0=$SECONDS
elapsed() { echo "$((SECONDS - T0)) s"; }

# --- a one-node Slurm --------------------------------------------------------
HOST=$(hostname -s)
mkdir -p "$TMP/etc" "$TMP/state" "$TMP/spool" /run/munge
chown slurm:slurm "$TMP/state"
chown munge:munge /run/munge
[ -f /etc/munge/munge.key ] || { /usr/sbin/mungekey --create; chown munge:munge /etc/munge/munge.key; }
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  say "a munged is already running here (not started by this script): using it"
else
  setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged --foreground >"$TMP/munged.log" 2>&1 &
  DAEMONS+=("munged:$!")
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.2; done
  munge -n 2>/dev/null | unmunge >/dev/null 2>&1 || fail "munged did not start ($(tail -1 "$TMP/munged.log"))"
fi

MEM_MB=$(($(awk '/^MemTotal:/ { print $2 }' /proc/meminfo) * 8 / 10 / 1024))
export SLURM_CONF=$TMP/etc/slurm.conf
JOBCOMP=$TMP/state/jobcomp.log
cat >"$SLURM_CONF" <<EOF
ClusterName=pwsim-check
SlurmctldHost=$HOST
SlurmUser=slurm
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MailProg=/bin/true
ReturnToService=2
StateSaveLocation=$TMP/state
SlurmdSpoolDir=$TMP/spool
SlurmctldPidFile=$TMP/slurmctld.pid
SlurmdPidFile=$TMP/slurmd.pid
SlurmctldLogFile=$TMP/slurmctld.log
SlurmdLogFile=$TMP/slurmd.log
JobCompType=jobcomp/filetxt
JobCompLoc=$JOBCOMP
NodeName=$HOST CPUs=$(nproc) RealMemory=$MEM_MB State=UNKNOWN
PartitionName=check Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
/usr/sbin/slurmctld -D -i >"$TMP/slurmctld.out" 2>&1 &
DAEMONS+=("slurmctld:$!")
/usr/sbin/slurmd -D >"$TMP/slurmd.out" 2>&1 &
DAEMONS+=("slurmd:$!")
for _ in $(seq 30); do
  [ "$(timeout 5 sinfo -h -o %T 2>/dev/null)" = idle ] && break
  sleep 1
done
[ "$(timeout 5 sinfo -h -o %T 2>/dev/null)" = idle ] ||
  fail "the one-node Slurm did not come up in 30 s (see $TMP/slurmctld.log and $TMP/slurmd.log)"
say "Slurm up: node $HOST, $(nproc) CPUs, $MEM_MB MB, job completion log $JOBCOMP ($(elapsed))"

# --- the runs ----------------------------------------------------------------
RUN_ALL=("$PY" "$ROOT/experiments/run_all.py" --quick)
# In its own process group, as from a terminal; a background job of a script
# starts with SIGINT ignored, which would make snakemake deaf to Ctrl-C.
start() { setsid env --default-signal=INT "${RUN_ALL[@]}" --out "$TMP/slurm/out" "${SLURM[@]}" >"$1" 2>&1 & RUN=$! WORKFLOW=$!; }
SLURM=(-- --profile "$PROFILE")
queue() { timeout 10 squeue -h -o "$1" 2>/dev/null || true; }
wait_exit() { # PID SECONDS: sets STATUS to the workflow's exit status; fails when it takes longer
  local pid=$1
  for _ in $(seq "$(($2 * 2))"); do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
  kill -0 "$pid" 2>/dev/null && fail "the workflow (PID $pid) did not exit within $2 s"
  STATUS=0
  wait "$pid" || STATUS=$?
  WORKFLOW=
}
state() { # JOBID FIELD: the field of the job's last line in Slurm's job completion log
  grep "^JobId=$1 " "$JOBCOMP" | tail -1 | grep -o " $2=[^ ]*" | cut -d= -f2
}
submitted() { grep -o "with external jobid '[0-9]*'" "$1" | grep -o "[0-9]*" | sort -n; }
wait_for() { # SECONDS COMMAND...: until COMMAND prints something
  local until=$((SECONDS + $1)) out
  shift
  while ((SECONDS < until)); do
    out=$("$@" || true)
    [ -n "$out" ] && { echo "$out"; return 0; }
    sleep 0.5
  done
  return 1
}

mkdir -p "$TMP/local" "$TMP/slurm"
(cd "$TMP/local" && "${RUN_ALL[@]}" --out "$TMP/local/out") >"$TMP/local/run.log" 2>&1 ||
  fail "the local quick run failed (see $TMP/local/run.log)"
say "local quick run done ($(elapsed))"

cd "$TMP/slurm"
# 1. Ctrl-C while jobs are queued: Snakemake cancels what it submitted.
start "$TMP/slurm/run1.log"
queued() { [[ "$(queue %t | sort -u | tr '\n' ' ')" == *"PD R "* ]] && echo yes; }
wait_for 120 queued >/dev/null || fail "no job running and one pending within 120 s (see $TMP/slurm/run1.log)"
kill -INT -- "-$RUN"
wait_exit "$RUN" 60
queue_empty() { local q; q=$(timeout 10 squeue -h -o %i) && [ -z "$q" ] && echo yes; }
wait_for 10 queue_empty >/dev/null || fail "after Ctrl-C, Slurm still holds jobs: $(queue %i | tr '\n' ' ')(see $TMP/slurm/run1.log)"
SUBMITTED1=$(submitted "$TMP/slurm/run1.log")
for id in $SUBMITTED1; do
  [[ "$(state "$id" JobState)" =~ ^(CANCELLED|COMPLETED)$ ]] ||
    fail "Slurm job $id of the interrupted run: '$(state "$id" JobState)' in the job completion log, not CANCELLED or COMPLETED"
done
say "Ctrl-C: the workflow exited ($STATUS) and Slurm's queue is empty: $(grep -c " JobState=CANCELLED " "$JOBCOMP")" \
  "of the $(wc -w <<<"$SUBMITTED1") jobs it had submitted were cancelled, the others had completed ($(elapsed))"

# 2. Run again; cancel one job that has been running for 3 s, of a rule that
# takes 20 s or more (so it is still running when scancel reaches it).
start "$TMP/slurm/run2.log"
LONG_RULES="error_vs_time|mimd_balancing|predictions|time_breakdown|view_sweep"
running3s() {
  queue "%i %j %t %M" | awk -v long="^pwsim-($LONG_RULES)\$" \
    '$2 ~ long && $3 == "R" && $4 ~ /^0:(0[3-9]|[1-5][0-9])$/ { print $1, $2; exit }'
}
VICTIM=$(wait_for 300 running3s) || fail "no job ran for 3 s within 300 s (see $TMP/slurm/run2.log)"
read -r VICTIM_ID VICTIM_NAME <<<"$VICTIM"
scancel "$VICTIM_ID" || fail "scancel $VICTIM_ID failed"
say "scancel $VICTIM_ID ($VICTIM_NAME, running for 3 s or more)"
wait_exit "$RUN" 1800
[ "$STATUS" -eq 0 ] || fail "the resumed workflow exited $STATUS after the scancel (see $TMP/slurm/run2.log)"
say "the resumed workflow finished ($(elapsed))"

# --- the checks --------------------------------------------------------------
LOG2=$TMP/slurm/run2.log
VICTIM_RULE=${VICTIM_NAME#pwsim-}
grep -q "Error executing rule $VICTIM_RULE on cluster (jobid: [0-9]*, external: $VICTIM_ID," "$LOG2" ||
  fail "the cancelled job $VICTIM_ID was not reported as failed (see $LOG2)"
SNAKE_ID=$(sed -n "s/.*Error executing rule $VICTIM_RULE on cluster (jobid: \([0-9]*\), external: $VICTIM_ID,.*/\1/p" "$LOG2")
grep -q "Trying to restart job $SNAKE_ID\." "$LOG2" || fail "the cancelled job $VICTIM_ID was not restarted (see $LOG2)"
[ "$(state "$VICTIM_ID" JobState)" = CANCELLED ] ||
  fail "Slurm's job completion log does not have job $VICTIM_ID as CANCELLED"
RESTART_ID=$(grep -o "Submitted job $SNAKE_ID with external jobid '[0-9]*'" "$LOG2" | tail -1 | grep -o "'[0-9]*'" | tr -d "'")
[ -n "$RESTART_ID" ] && [ "$RESTART_ID" != "$VICTIM_ID" ] || fail "no second submission of job $SNAKE_ID in $LOG2"
say "job $VICTIM_ID was reported failed and restarted as Slurm job $RESTART_ID"

SUBMITTED=$(submitted "$LOG2")
[ -n "$SUBMITTED" ] || fail "the resumed workflow submitted no jobs (see $LOG2)"
for id in $SUBMITTED; do
  [ "$id" = "$VICTIM_ID" ] && continue
  [ "$(state "$id" JobState)" = COMPLETED ] || fail "Slurm job $id: '$(state "$id" JobState)' in the job completion log, not COMPLETED"
  [ "$(state "$id" ExitCode)" = 0:0 ] || fail "Slurm job $id: exit code $(state "$id" ExitCode)"
  [ "$(state "$id" NodeList)" = "$HOST" ] || fail "Slurm job $id ran on '$(state "$id" NodeList)', not $HOST"
done
say "the resumed run's $(wc -w <<<"$SUBMITTED") jobs are in Slurm's job completion log: the cancelled one CANCELLED," \
  "the others COMPLETED on $HOST with exit code 0:0"

STRAY=$(find "$TMP/slurm" "$ROOT" -maxdepth 1 -name "slurm-*.out" | head -3)
[ -z "$STRAY" ] || fail "Slurm output files outside .snakemake/log: $STRAY"
[ -n "$(find "$TMP/slurm/.snakemake/log" -name "slurm-*.out" | head -1)" ] || fail "no Slurm output file in .snakemake/log"

# report.md without what differs between any two runs: the host's wall-clock
# seconds (the last column of the tables headed "Wall (s)" or "wall_s"), its
# peak memory ("# peak memory" lines), the benchmark sections (headed
# "## Benchmark: ", every figure in them the host's: bench_scale's walls,
# peaks and their fitted exponents) and the results folder's own path.
figures() { # REPORT OUT_DIR
  sed "s|$2/|OUT/|g" "$1" | awk '
    /^## Benchmark: / { bench = 1; print; next }
    bench && /^## / { bench = 0 }
    bench { next }
    /^# peak memory / { next }
    /(\| Wall \(s\) \||wall_s)$/ { wall = 1; print; next }
    wall && (NF == 0 || /^```/) { wall = 0 }
    wall && /^\|/ { sub(/\| *[0-9.]+ \|$/, "| |") }
    wall && !/^\|/ { sub(/ +[0-9.]+$/, "") }
    { print }'
}
diff <(figures "$TMP/local/out/report.md" "$TMP/local/out") <(figures "$TMP/slurm/out/report.md" "$TMP/slurm/out") \
  >"$TMP/report.diff" || fail "report.md differs from the local quick run's beyond wall-clock and memory figures (see $TMP/report.diff)"
say "report.md is the local run's but for $(diff "$TMP/local/out/report.md" "$TMP/slurm/out/report.md" | grep -c '^<')" \
  "lines of wall-clock seconds, peak memory and the results folder's path"
stop_daemons
say "OK: daemons stopped; $(elapsed) in all"
