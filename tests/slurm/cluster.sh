#!/usr/bin/env bash
# A throwaway one-node Slurm cluster (slurmctld + slurmd + its own munged) living entirely in a
# folder the caller made, for tests that need a real scheduler.
#
#   cluster.sh start DIR            start it; prints "export SLURM_CONF=DIR/slurm.conf" on stdout
#   cluster.sh stop DIR             stop exactly the daemons recorded in DIR
#   cluster.sh run DIR -- CMD...    start, run CMD with SLURM_CONF set, stop (also on failure or a
#                                   signal); exits with CMD's status
#
# Exit 77 (CTest's "skipped") only when the Slurm/munge packages are missing; any other start failure
# exits 1 after printing the daemons' logs. Nothing global is touched: several clusters can run at
# once, each on its own free ports and munge socket.
#
# Environment (all optional):
#   ARMSIM_SLURMCTLD_PORT, ARMSIM_SLURMD_PORT   fixed ports instead of free ones picked at random
#   ARMSIM_SLURM_START_TIMEOUT                  seconds to wait for the node to be idle [60]
#   ARMSIM_SLURM_STOP_TIMEOUT                   seconds per daemon before SIGKILL [10]
#   ARMSIM_SLURM_MEMORY                         the node's RealMemory in MB [1024]
set -euo pipefail

# The daemons live in sbin, which a non-root or non-login PATH may lack.
PATH="$PATH:/usr/sbin:/sbin"

D=""          # the cluster's folder (absolute)
PHASE=idle    # idle | starting | up | running
CMD_PID=""
MUNGE_DIR=""   # munged's folder: DIR/munge, or one in /tmp when DIR is closed to user munge
SIGNALLED=""

usage() {
  sed -n '5,8p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}

say() { echo "cluster.sh: $*" >&2; }

have_packages() {
  local c
  for c in slurmctld slurmd munged sinfo squeue scancel setpriv; do
    command -v "$c" >/dev/null 2>&1 || return 1
  done
  id munge >/dev/null 2>&1  # the munge package's user; munged refuses to share root's key paths
}

set_dir() {
  [[ -n ${1-} ]] || usage
  [[ -d $1 ]] || { say "no such folder: $1"; exit 1; }
  D=$(cd "$1" && pwd -P)
}

now() { date +%s.%N; }

# A recorded daemon is pid + start time (clock ticks since boot, /proc/PID/stat field 22): a
# reused pid has another start time, so it is never signalled. (Not the command line: munged's
# reads back empty for a moment after it starts.)
start_time_of() {
  local stat f
  read -r stat 2>/dev/null <"/proc/$1/stat" || return 1
  read -ra f <<<"${stat##*) }"
  [[ ${f[0]} != Z ]] || return 1  # a zombie has exited
  echo "${f[19]}"
}

# Also kept in memory, so that run's trap still stops the daemons if DIR vanished under it.
declare -A MEM_PID=() MEM_START=()
record_pid() {
  MEM_PID[$1]=$2
  MEM_START[$1]=$(start_time_of "$2" || true)
  echo "$2" >"$D/pids/$1.pid"
  echo "${MEM_START[$1]}" >"$D/pids/$1.start"
}

recorded_pid() { cat "$D/pids/$1.pid" 2>/dev/null || echo "${MEM_PID[$1]-}"; }

daemon_alive() {
  local pid=${MEM_PID[$1]-} start=${MEM_START[$1]-} now_start
  read -r pid 2>/dev/null <"$D/pids/$1.pid" || true
  read -r start 2>/dev/null <"$D/pids/$1.start" || true
  [[ $pid =~ ^[0-9]+$ && -n $start ]] || return 1
  now_start=$(start_time_of "$pid") || return 1
  [[ $now_start == "$start" ]]
}

# The session id of PID (/proc/PID/stat field 6).
session_of() {
  local stat f
  read -r stat 2>/dev/null <"/proc/$1/stat" || return 1
  read -ra f <<<"${stat##*) }"
  echo "${f[3]}"
}

# A port is taken if any socket but a TIME-WAIT one uses it locally (Slurm binds with SO_REUSEADDR).
port_in_use() {
  if command -v ss >/dev/null 2>&1; then
    ss -Htan | awk -v p=":$1" '$1 != "TIME-WAIT" && substr($4, length($4) - length(p) + 1) == p { f = 1 }
                               END { exit !f }'
  else
    (: <>"/dev/tcp/127.0.0.1/$1") 2>/dev/null
  fi
}

# Two free ports below the kernel's ephemeral range, or the ones the caller fixed.
pick_ports() {
  if [[ -n ${ARMSIM_SLURMCTLD_PORT-} || -n ${ARMSIM_SLURMD_PORT-} ]]; then
    CTLD_PORT=${ARMSIM_SLURMCTLD_PORT:-6817}
    SLURMD_PORT=${ARMSIM_SLURMD_PORT:-$((CTLD_PORT + 1))}
    return 0
  fi
  local _ p
  for _ in $(seq 1 100); do
    p=$((20000 + (RANDOM * 32768 + RANDOM) % 6000 * 2))
    if ! port_in_use "$p" && ! port_in_use $((p + 1)); then
      CTLD_PORT=$p SLURMD_PORT=$((p + 1))
      return 0
    fi
  done
  return 1
}

print_logs() {
  local f
  for f in "$D"/log/*; do
    [[ -s $f ]] || continue
    # A daemon's stderr repeats its log file, except for what it said before opening it.
    [[ $f == *.stderr && -s ${f%.stderr}.log ]] && continue
    echo "----- $f (last 60 lines)" >&2
    tail -n 60 "$f" >&2
  done
}

start_failed() {
  say "start failed: $*"
  print_logs
  exit 1  # the EXIT trap stops whatever did start
}

write_conf() {
  local host=$1
  cat >"$D/slurm.conf" <<EOF
# Written by tests/slurm/cluster.sh for a throwaway one-node cluster; everything lives in $D.
ClusterName=armsim
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$MUNGE_DIR/munge.socket
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
# No mail on this machine; the default sendmail path only earns an error line.
MailProg=/bin/true
StateSaveLocation=$D/slurm/state
SlurmdSpoolDir=$D/slurm/spool
SlurmctldPidFile=$D/slurm/run/slurmctld.pid
SlurmdPidFile=$D/slurm/run/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=${ARMSIM_SLURM_MEMORY:-1024} State=UNKNOWN
PartitionName=test Nodes=$host Default=YES State=UP MaxTime=INFINITE
EOF
}

start_cluster() {
  local t0 host sock deadline state d
  t0=$(now)
  # Checked before PHASE=starting, so that the EXIT trap leaves that other cluster alone.
  if [[ -e $D/pids ]] && { daemon_alive slurmctld || daemon_alive slurmd || daemon_alive munged; }; then
    say "start failed: a cluster recorded in $D is still running (cluster.sh stop $D)"
    exit 1
  fi
  PHASE=starting
  [[ $(id -u) == 0 ]] || start_failed "needs root (SlurmUser=root, and munged is started as user munge)"
  host=$(hostname -s)
  # sun_path holds 108 bytes; slurmd's step sockets in the spool folder are longer still.
  (( ${#D} <= 70 )) || start_failed "folder path too long for Unix sockets (${#D} > 70 chars): $D"

  rm -rf "$D/pids" "$D/log" "$D/slurm" "$D/munge"
  mkdir -p "$D/pids" "$D/log" "$D/slurm/state" "$D/slurm/spool" "$D/slurm/run" "$D/munge"
  # munged runs as user munge: it must be able to reach its folder, and insists that the socket's
  # folder be executable by all.
  chmod 711 "$D"
  MUNGE_DIR=$D/munge
  if ! setpriv --reuid=munge --regid=munge --init-groups -- test -x "$D"; then
    # A parent folder is closed to others (e.g. a private TMPDIR, as CI's): munged's files go to
    # a folder of their own in /tmp, named in DIR so that stop removes it.
    MUNGE_DIR=$(mktemp -d /tmp/armsim-munge.XXXXXX)
    echo "$MUNGE_DIR" >"$D/munge.dir"
  fi
  sock=$MUNGE_DIR/munge.socket
  chown munge:munge "$MUNGE_DIR"
  chmod 755 "$MUNGE_DIR"
  head -c 1024 /dev/urandom >"$MUNGE_DIR/munge.key"
  chown munge:munge "$MUNGE_DIR/munge.key"
  chmod 400 "$MUNGE_DIR/munge.key"
  setpriv --reuid=munge --regid=munge --init-groups -- test -x "$MUNGE_DIR" ||
    start_failed "user munge cannot reach $MUNGE_DIR (a parent folder closed to others?)"

  # -F: munged stays in the foreground so $! is its pid (setsid and setpriv exec it) and it stays
  # our child. setsid: a terminal's Ctrl-C goes to our process group; the daemons must not get it
  # (slurmctld and slurmd would shut down by themselves, out of order), only our trap.
  setsid setpriv --reuid=munge --regid=munge --init-groups -- \
    munged -F --socket="$sock" --key-file="$MUNGE_DIR/munge.key" --pid-file="$MUNGE_DIR/munged.pid" \
    --log-file="$MUNGE_DIR/munged.log" --seed-file="$MUNGE_DIR/munged.seed" \
    </dev/null >"$D/log/munged.log" 2>&1 9>&- &
  record_pid munged $!
  deadline=$((SECONDS + 10))
  until [[ -S $sock ]]; do
    daemon_alive munged || start_failed "munged exited"
    (( SECONDS < deadline )) || start_failed "munged made no socket in 10 s"
    sleep 0.05
  done

  # Two clusters starting at once could pick the same free ports: serialize from the pick until
  # both daemons have bound theirs (the node is idle only after slurmd registered).
  if command -v flock >/dev/null 2>&1; then
    exec 9>>"${TMPDIR:-/tmp}/armsim-slurm-ports.lock"
    flock -w 120 9 || start_failed "timed out waiting for the port lock"
  fi
  pick_ports || start_failed "found no two free ports in 20000-32000"
  echo "$CTLD_PORT $SLURMD_PORT" >"$D/ports"
  write_conf "$host"

  # -D: in the foreground, for the same reasons as munged; 9>&-: the daemons must not hold the lock.
  for d in slurmctld slurmd; do
    setsid "$d" -D -f "$D/slurm.conf" </dev/null >"$D/log/$d.stderr" 2>&1 9>&- &
    record_pid "$d" $!
  done

  deadline=$((SECONDS + ${ARMSIM_SLURM_START_TIMEOUT:-60}))
  while :; do
    for d in munged slurmctld slurmd; do
      daemon_alive "$d" || start_failed "$d exited"
    done
    state=$(SLURM_CONF="$D/slurm.conf" timeout 10 sinfo -h -N -n "$host" -o %t 2>/dev/null || true)
    [[ $state == idle ]] && break
    (( SECONDS < deadline )) ||
      start_failed "node not idle after ${ARMSIM_SLURM_START_TIMEOUT:-60} s (state: ${state:-none})"
    sleep 0.1
  done
  if command -v flock >/dev/null 2>&1; then
    flock -u 9
    exec 9>&-
  fi
  PHASE=up
  say "up in $(awk -v a="$t0" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }') s" \
    "(ports $CTLD_PORT/$SLURMD_PORT, $D)"
}

# SIGTERM, then SIGKILL after the bound; returns once the daemon is gone.
stop_daemon() {
  local name=$1 pid deadline
  daemon_alive "$name" || return 0
  pid=$(recorded_pid "$name")
  kill -TERM "$pid" 2>/dev/null || true
  deadline=$((SECONDS + ${ARMSIM_SLURM_STOP_TIMEOUT:-10}))
  while daemon_alive "$name"; do
    if (( SECONDS >= deadline )); then
      say "$name ($pid) ignored SIGTERM for ${ARMSIM_SLURM_STOP_TIMEOUT:-10} s: SIGKILL"
      kill -KILL "$pid" 2>/dev/null || true
      deadline=$((SECONDS + 5))
      while daemon_alive "$name" && (( SECONDS < deadline )); do sleep 0.05; done
      if daemon_alive "$name"; then say "$name ($pid) still there after SIGKILL"; fi
      return 0
    fi
    sleep 0.05
  done
}

# Job steps outlive slurmd (slurmstepd daemonizes): cancel the jobs while the controller can.
stop_jobs() {
  local ids deadline
  [[ -f $D/slurm.conf ]] || return 0
  if daemon_alive slurmctld; then
    ids=$(SLURM_CONF="$D/slurm.conf" timeout 5 squeue -h -o %A 2>/dev/null || true)
    if [[ -n $ids ]]; then
      # shellcheck disable=SC2086  # one id per word
      SLURM_CONF="$D/slurm.conf" timeout 5 scancel $ids 2>/dev/null || true
      deadline=$((SECONDS + 15))
      while [[ -n $(SLURM_CONF="$D/slurm.conf" timeout 5 squeue -h -o %A 2>/dev/null || true) ]] &&
        (( SECONDS < deadline )); do
        sleep 0.1
      done
    fi
  fi
}

# The fallback when the controller could not cancel them: this cluster's slurmstepd is the one
# holding this DIR's slurmd log open; it leads a session of its own with the job's processes, so
# that session is ended. (Only slurmstepd: a "tail -f" of the log must not cost a terminal.)
kill_stray_steps() {
  local fd pid sid sids=() p s own_sid comm
  own_sid=$(session_of $$)
  while read -r fd; do
    pid=${fd#/proc/}
    pid=${pid%%/*}
    read -r comm 2>/dev/null <"/proc/$pid/comm" || continue
    [[ $comm == slurmstepd* ]] || continue
    sid=$(session_of "$pid") || continue
    # Never our own session, nor init's.
    if [[ $sid -gt 1 && $sid != "$own_sid" ]]; then sids+=("$sid"); fi
  done < <(find /proc/[0-9]*/fd -maxdepth 1 -lname "$D/log/slurmd.log*" 2>/dev/null || true)
  (( ${#sids[@]} )) || return 0
  say "ending stray job steps (sessions ${sids[*]})"
  for p in /proc/[0-9]*; do
    pid=${p#/proc/}
    sid=$(session_of "$pid") || continue
    for s in "${sids[@]}"; do
      if [[ $sid == "$s" ]]; then kill -KILL "$pid" 2>/dev/null || true; fi
    done
  done
}

stop_cluster() {
  local d
  [[ -d $D/pids || ${#MEM_PID[@]} -gt 0 ]] || return 0
  stop_jobs
  stop_daemon slurmd
  kill_stray_steps
  stop_daemon slurmctld
  stop_daemon munged  # last: the others talk to it while they stop
  for d in slurmd slurmctld munged; do
    daemon_alive "$d" || rm -f "$D/pids/$d.pid" "$D/pids/$d.start" 2>/dev/null || true
  done
  # munged's own folder outside DIR, if start made one (and munged is gone).
  if [[ -f $D/munge.dir ]] && ! daemon_alive munged; then
    local m
    m=$(<"$D/munge.dir")
    [[ $m == /tmp/armsim-munge.* ]] && rm -rf "$m"
    rm -f "$D/munge.dir"
  fi
}

on_exit() {
  local rc=$?
  # The cleanup is bounded; a second Ctrl-C must not cut it short and leave daemons behind.
  trap '' INT TERM HUP
  trap - EXIT
  if [[ $PHASE == starting && -z $SIGNALLED ]]; then
    # An unexpected failure under set -e: still a start failure, with the logs.
    if (( rc != 1 )); then say "start failed (status $rc)"; print_logs; fi
    rc=1
  fi
  if [[ -n $CMD_PID ]]; then
    kill -TERM -- "-$CMD_PID" 2>/dev/null || kill -TERM "$CMD_PID" 2>/dev/null || true
  fi
  if [[ $PHASE == starting || $PHASE == running ]]; then
    stop_cluster
  fi
  exit "$rc"
}

on_signal() {
  SIGNALLED=$1
  say "caught SIG$1: stopping the cluster"
  case $1 in INT) exit 130 ;; TERM) exit 143 ;; *) exit 129 ;; esac  # on_exit does the work
}

missing_packages() {
  say "skipped: slurmctld, slurmd, munged, sinfo, squeue, scancel or user munge missing" \
    "(Debian: apt-get install slurmctld slurmd slurm-client munge)"
  # CI (ARMSIM_REQUIRE_TOOLS=1) must not pass by skipping.
  [ "${ARMSIM_REQUIRE_TOOLS:-0}" = 1 ] && { say "ARMSIM_REQUIRE_TOOLS=1: a missing tool fails"; exit 1; }
  exit 77
}

main() {
  local verb=${1-}
  (( $# )) && shift
  trap on_exit EXIT
  trap 'on_signal INT' INT
  trap 'on_signal TERM' TERM
  trap 'on_signal HUP' HUP
  case $verb in
    start)
      (( $# == 1 )) || usage
      have_packages || missing_packages
      set_dir "$1"
      start_cluster
      printf 'export SLURM_CONF=%q\n' "$D/slurm.conf"
      ;;
    stop)
      (( $# == 1 )) || usage
      set_dir "$1"
      stop_cluster
      ;;
    run)
      (( $# >= 1 )) || usage
      set_dir "$1"
      shift
      [[ ${1-} == -- ]] && shift
      (( $# )) || usage
      have_packages || missing_packages
      start_cluster
      PHASE=running
      export SLURM_CONF="$D/slurm.conf"
      # CMD in the background, so a signal reaches our trap at once instead of after CMD ends;
      # setsid gives it its own process group, so the trap can end all of it. Keep our stdin.
      if { true <&0; } 2>/dev/null; then
        setsid -w "$@" <&0 &
      else
        setsid -w "$@" &
      fi
      CMD_PID=$!
      local rc=0
      wait "$CMD_PID" || rc=$?
      CMD_PID=""
      exit "$rc"
      ;;
    *) usage ;;
  esac
}

main "$@"
