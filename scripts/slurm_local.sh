#!/usr/bin/env bash
# A private one-node Slurm on loopback, for the Slurm executor's tests and CI. Needs root and Debian's
# slurm-wlm and munge (scripts/install_deps.sh). Nothing under /etc is read or written: the state folder
# holds slurm.conf, a munge key, the private munged's socket, the daemons' spool, state, logs and pid files.
#
#   scripts/slurm_local.sh start  [STATE_DIR]   start munged, slurmctld, slurmd; wait until the node is idle;
#                                               print `export SLURM_CONF=STATE_DIR/slurm.conf` on stdout
#   scripts/slurm_local.sh stop   [STATE_DIR]   cancel its jobs, stop what start started (idempotent)
#   scripts/slurm_local.sh status [STATE_DIR]   exit 0 when all three daemons run and the node answers
#
# STATE_DIR defaults to $TMPDIR/ivorybill-slurm ($TMPDIR: /tmp when unset). Ports: IVORYBILL_SLURM_PORT (slurmctld, default 16817) and
# that + 1 (slurmd), so that a site's own Slurm on the default 6817/6818 is left alone. Job state is cleared
# on every start (slurmctld -c): this cluster is for tests, a restart must not rerun a crashed test's jobs.
set -euo pipefail
# The daemons live in /usr/sbin, which a non-login environment (CI) may leave off PATH.
export PATH="$PATH:/usr/sbin:/sbin"

action="${1:-}"
state_dir="${2:-${TMPDIR:-/tmp}/ivorybill-slurm}"
ctld_port="${IVORYBILL_SLURM_PORT:-16817}"
slurmd_port=$((ctld_port + 1))
start_timeout=60

usage() {
  echo "usage: $0 start|stop|status [STATE_DIR]" >&2
  exit 2
}
say() { echo "slurm_local: $*" >&2; }

case "$action" in start | stop | status) ;; *) usage ;; esac
mkdir -p "$state_dir"
state_dir="$(cd "$state_dir" && pwd)"
conf="$state_dir/slurm.conf"
munge_dir="$state_dir/munge"
munge_socket="$munge_dir/munge.socket"
export SLURM_CONF="$conf"
# One start/stop at a time per state folder. The daemons are started with fd 9 closed so that they do not
# hold the lock after the script exits.
exec 9>"$state_dir/.lock"
if ! flock -w 120 9; then
  say "another slurm_local.sh holds $state_dir/.lock for over 120 s"
  exit 1
fi

# The pid in FILE when that process is alive and runs the program NAME (a reused pid is not ours).
live_pid() {
  local file="$1" name="$2" pid
  [ -s "$file" ] || return 1
  pid="$(tr -dc '0-9' <"$file")"
  [ -n "$pid" ] && [ -r "/proc/$pid/cmdline" ] || return 1
  tr '\0' ' ' <"/proc/$pid/cmdline" | grep -q "$name" || return 1
  echo "$pid"
}

stop_daemon() {
  local file="$1" name="$2" pid _
  if pid="$(live_pid "$file" "$name")"; then
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 1 50); do
      [ -d "/proc/$pid" ] || break
      sleep 0.2
    done
    if [ -d "/proc/$pid" ]; then
      say "$name ($pid) did not stop on SIGTERM within 10 s; sending SIGKILL"
      kill -KILL "$pid" 2>/dev/null || true
    fi
  fi
  rm -f "$file"
}

# "idle" only when slurmd has registered: sinfo marks a node that does not respond "idle*".
node_state() { timeout 10 sinfo -h -N -n "$node" -o '%t' 2>/dev/null | head -n1 | tr -d ' '; }

all_running() {
  live_pid "$munge_dir/munged.pid" munged >/dev/null &&
    live_pid "$state_dir/slurmctld.pid" slurmctld >/dev/null &&
    live_pid "$state_dir/slurmd.pid" slurmd >/dev/null
}

print_logs() {
  local f
  for f in "$state_dir/log/munged.log" "$state_dir/log/slurmctld.log" "$state_dir/log/slurmd.log"; do
    [ -f "$f" ] || continue
    echo "---- last lines of $f" >&2
    tail -n 25 "$f" >&2
  done
}

do_stop() {
  if live_pid "$state_dir/slurmctld.pid" slurmctld >/dev/null; then
    # Jobs first: with proctrack/linuxproc a job's processes outlive a stopped slurmd.
    local jobs
    jobs="$(timeout 10 squeue -h -o '%A' 2>/dev/null | sort -u | tr '\n' ' ' || true)"
    if [ -n "${jobs// /}" ]; then
      # shellcheck disable=SC2086
      timeout 10 scancel $jobs 2>/dev/null || true
      sleep 1
    fi
  fi
  stop_daemon "$state_dir/slurmd.pid" slurmd
  stop_daemon "$state_dir/slurmctld.pid" slurmctld
  stop_daemon "$munge_dir/munged.pid" munged
}

require() {
  local missing=() p
  for p in munged slurmctld slurmd sinfo sbatch; do
    command -v "$p" >/dev/null 2>&1 || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    say "missing programs: ${missing[*]} (install the Debian packages slurm-wlm and munge: scripts/install_deps.sh)"
    exit 1
  fi
  if [ "$(id -u)" -ne 0 ]; then
    say "must run as root (slurmd runs jobs as their users; munged and slurmctld are started here as root)"
    exit 1
  fi
}

write_conf() {
  # The node line as slurmd measures it, with RealMemory 5 % below the measured one so that the node is
  # never drained for having less memory than declared.
  local measured cpus real_mem mem
  measured="$(slurmd -C | head -n1)"
  cpus="$(sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' <<<"$measured")"
  real_mem="$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$measured")"
  if [ -z "$cpus" ] || [ -z "$real_mem" ]; then
    say "cannot read CPUs/RealMemory from 'slurmd -C': $measured"
    exit 1
  fi
  mem=$((real_mem * 95 / 100))
  local node_line
  node_line="$(sed -e "s/^NodeName=[^ ]*/NodeName=$node NodeAddr=127.0.0.1/" -e "s/RealMemory=[0-9]*/RealMemory=$mem/" <<<"$measured")"
  cat >"$conf.tmp" <<EOF
# Written by scripts/slurm_local.sh: a private one-node test cluster on loopback.
ClusterName=ivorybill
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$munge_socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
# Without a default a job without --mem would take the whole node's memory, and run alone.
DefMemPerCPU=$((mem / cpus))
SchedulerType=sched/backfill
# Start jobs at once (defaults wait up to 3 s after a submission and 30 s between backfill passes): a
# 6-task array of 1 s tasks, 2 at a time, then takes about 4.5 s instead of 10 s.
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0,bf_interval=1
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
SlurmctldTimeout=60
SlurmdTimeout=120
InactiveLimit=0
KillWait=5
MinJobAge=300
StateSaveLocation=$state_dir/ctld_state
SlurmdSpoolDir=$state_dir/slurmd_spool
SlurmctldPidFile=$state_dir/slurmctld.pid
SlurmdPidFile=$state_dir/slurmd.pid
SlurmctldLogFile=$state_dir/log/slurmctld.log
SlurmdLogFile=$state_dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
$node_line
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
  mv -f "$conf.tmp" "$conf"
}

start_munged() {
  mkdir -p "$munge_dir"
  chmod 700 "$munge_dir"
  if [ ! -s "$munge_dir/munge.key" ]; then
    # 1024 random bytes, as mungekey makes them; readable by root only (munged checks).
    (umask 077 && dd if=/dev/urandom of="$munge_dir/munge.key.tmp" bs=1024 count=1 status=none)
    mv -f "$munge_dir/munge.key.tmp" "$munge_dir/munge.key"
  fi
  chmod 600 "$munge_dir/munge.key"
  rm -f "$munge_socket" "$munge_socket.lock"
  # --force: munged runs as root here and its folders live under /tmp (sticky, world-writable parent).
  munged --force --socket="$munge_socket" --key-file="$munge_dir/munge.key" \
    --pid-file="$munge_dir/munged.pid" --log-file="$state_dir/log/munged.log" \
    --seed-file="$munge_dir/munged.seed" </dev/null 9>&- >>"$state_dir/log/munged.start.log" 2>&1
}

do_start() {
  require
  node="$(hostname -s)"
  local current=""
  # Running with the node up (idle, or busy with jobs): leave it be. Anything else is restarted.
  if all_running && current="$(node_state)" && [[ "$current" =~ ^(idle|mix|alloc|comp)$ ]]; then
    say "already running in $state_dir (node $node: $current)"
    echo "export SLURM_CONF=$conf"
    return 0
  fi
  # Whatever a previous run left (some daemons alive, stale pid files) is stopped and started anew.
  do_stop
  mkdir -p "$state_dir/log" "$state_dir/ctld_state"
  rm -rf "$state_dir/slurmd_spool"
  mkdir -p "$state_dir/slurmd_spool"
  local t0=$SECONDS
  write_conf
  start_munged || {
    say "munged did not start"
    print_logs
    cat "$state_dir/log/munged.start.log" >&2 2>/dev/null || true
    do_stop
    exit 1
  }
  slurmctld -c -f "$conf" </dev/null 9>&- >>"$state_dir/log/slurmctld.start.log" 2>&1 || {
    say "slurmctld did not start"
    cat "$state_dir/log/slurmctld.start.log" >&2 2>/dev/null || true
    print_logs
    do_stop
    exit 1
  }
  slurmd -f "$conf" -N "$node" </dev/null 9>&- >>"$state_dir/log/slurmd.start.log" 2>&1 || {
    say "slurmd did not start"
    cat "$state_dir/log/slurmd.start.log" >&2 2>/dev/null || true
    print_logs
    do_stop
    exit 1
  }
  local state=""
  while [ $((SECONDS - t0)) -lt $start_timeout ]; do
    state="$(node_state || true)"
    if [ "$state" = "idle" ]; then
      say "node $node idle after $((SECONDS - t0)) s (slurmctld port $ctld_port, slurmd port $slurmd_port)"
      echo "export SLURM_CONF=$conf"
      return 0
    fi
    # A daemon that died (a port in use, a bad conf) will not come back: say so now, not after 60 s.
    if [ $((SECONDS - t0)) -ge 3 ]; then
      local d
      for d in slurmctld slurmd; do
        if ! live_pid "$state_dir/$d.pid" "$d" >/dev/null; then
          say "$d exited during start-up"
          print_logs
          do_stop
          exit 1
        fi
      done
    fi
    sleep 0.5
  done
  say "node $node not idle after $start_timeout s (state '${state:-none}')"
  print_logs
  do_stop
  exit 1
}

case "$action" in
  start) do_start ;;
  stop)
    do_stop
    say "stopped ($state_dir)"
    ;;
  status)
    node="$(hostname -s)"
    if all_running; then
      echo "slurm_local: running in $state_dir, node $node: $(node_state || echo unknown)"
      exit 0
    fi
    echo "slurm_local: not running ($state_dir)"
    exit 1
    ;;
esac
