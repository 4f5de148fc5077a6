#!/usr/bin/env bash
# A single-node SLURM on this machine, for trying jobs/hairdeform.slurm.sh and for the tests and
# benchmarks that run it: munged, slurmctld and slurmd from Debian's packages (munge, slurmctld,
# slurmd; scripts/setup.sh installs them), each in the foreground under a private directory with
# its own munge key, slurm.conf for localhost and free ports, so it touches nothing in /etc and
# does not meet a SLURM already running here.
#
#   slurm_local.sh start DIR [SLOTS]   start the daemons (SLOTS CPUs, default: all), wait until
#                                      the node is idle; prints `export SLURM_CONF=DIR/slurm.conf`
#   slurm_local.sh stop DIR            stop them by the PIDs recorded at start
#
# start fails, naming the daemon and the end of its log, if a daemon does not come up; it stops
# what it started before failing.
set -euo pipefail

die() { echo "slurm_local: $*" >&2; exit 1; }

stop() {
  local dir="$1" name pid
  for name in slurmd slurmctld munged; do
    [ -f "$dir/run/$name.pid" ] || continue
    pid=$(cat "$dir/run/$name.pid")
    if kill "$pid" 2>/dev/null; then
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$dir/run/$name.pid"
  done
}

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# fail_start DIR DAEMON WHY: stop what started, print the daemon's log tail, exit 1.
fail_start() {
  local dir="$1" daemon="$2" why="$3"
  stop "$dir"
  echo "slurm_local: $daemon did not start: $why; the end of its output and log ($dir/log/):" >&2
  tail -q -n 15 "$dir/log/$daemon.out" "$dir/log/$daemon.log" >&2 2>/dev/null || true
  exit 1
}

start() {
  local dir="$1" slots="${2:-$(nproc)}" bin
  for bin in munged munge slurmctld slurmd sinfo sbatch; do
    command -v "$bin" >/dev/null || die "$bin is not installed (scripts/setup.sh installs munge, slurmctld, slurmd)"
  done
  [ -e "$dir/run/slurmctld.pid" ] && die "$dir already holds a running SLURM (stop it first)"
  mkdir -p "$dir"
  dir="$(cd "$dir" && pwd)"
  rm -rf "$dir/munge" "$dir/run" "$dir/state" "$dir/spool" "$dir/log"
  mkdir -p "$dir/munge" "$dir/run" "$dir/state" "$dir/spool" "$dir/log"
  # munged refuses a key or socket directory that others may write to.
  chmod 700 "$dir/munge"
  chmod 755 "$dir" "$dir/run"
  head -c 1024 /dev/urandom > "$dir/munge/munge.key"
  chmod 600 "$dir/munge/munge.key"

  local user
  user="$(id -un)"
  cat > "$dir/slurm.conf" <<EOF
ClusterName=hairdeform-local
SlurmctldHost=localhost
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/run/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.daemon.pid
SlurmdPidFile=$dir/run/slurmd.daemon.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
SchedulerParameters=sched_min_interval=0
MpiDefault=none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
MinJobAge=600
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$slots State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF

  munged --foreground --force --key-file="$dir/munge/munge.key" --socket="$dir/run/munge.socket" \
    --pid-file="$dir/run/munged.daemon.pid" --log-file="$dir/log/munged.log" \
    --seed-file="$dir/state/munged.seed" > "$dir/log/munged.out" 2>&1 &
  echo $! > "$dir/run/munged.pid"
  for _ in $(seq 50); do [ -S "$dir/run/munge.socket" ] && break; sleep 0.1; done
  munge -n -S "$dir/run/munge.socket" 2>/dev/null | unmunge -S "$dir/run/munge.socket" >/dev/null 2>&1 ||
    fail_start "$dir" munged "no credential from its socket"

  export SLURM_CONF="$dir/slurm.conf"
  slurmctld -D -f "$SLURM_CONF" > "$dir/log/slurmctld.out" 2>&1 &
  echo $! > "$dir/run/slurmctld.pid"
  slurmd -D -N localhost -f "$SLURM_CONF" > "$dir/log/slurmd.out" 2>&1 &
  echo $! > "$dir/run/slurmd.pid"

  local state=""
  for _ in $(seq 300); do
    kill -0 "$(cat "$dir/run/slurmctld.pid")" 2>/dev/null || fail_start "$dir" slurmctld "it exited"
    kill -0 "$(cat "$dir/run/slurmd.pid")" 2>/dev/null || fail_start "$dir" slurmd "it exited"
    state="$(sinfo -h -n localhost -o %t 2>/dev/null || true)"
    [ "$state" = "idle" ] && break
    sleep 0.1
  done
  [ "$state" = "idle" ] || fail_start "$dir" slurmd "the node is '${state:-unknown}' after 30 s, not idle"
  echo "export SLURM_CONF=$dir/slurm.conf"
}

case "${1:-}" in
  start) [ $# -ge 2 ] || die "usage: slurm_local.sh start DIR [SLOTS]"; start "$2" "${3:-}" ;;
  stop) [ $# -eq 2 ] || die "usage: slurm_local.sh stop DIR"; stop "$(cd "$2" && pwd)" ;;
  *) die "usage: slurm_local.sh start DIR [SLOTS] | stop DIR" ;;
esac
