#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for testing the batch scripts (tools/slurm/ci_test.sh).
#
#   tools/slurm/local_cluster.sh start [DIR]   install (apt) if missing, configure, start, wait
#   tools/slurm/local_cluster.sh stop  [DIR]   cancel its jobs, stop the daemons it started
#   tools/slurm/local_cluster.sh env   [DIR]   print `export SLURM_CONF=…` for a running one
#
# DIR (default $NEUMANN_SLURM_DIR, else /tmp/neumann-slurm) holds everything: the munge key,
# socket and log, slurm.conf, the controller's state, slurmd's spool, logs and pid files. Nothing
# under /etc is used or changed; client commands find this cluster through SLURM_CONF, which
# `start` and `env` print as a line to eval:
#
#   eval "$(tools/slurm/local_cluster.sh start)"; sinfo; …; tools/slurm/local_cluster.sh stop
#
# Runs as root (apt-get; slurmd starts jobs as their user). What this container needed, found by
# experiment (Debian bookworm, Slurm 22.05.8, munge 0.5.15, no systemd, cgroup v1 mounted):
# proctrack/linuxproc and task/none, no accounting and no job accounting gather, so that no
# cgroup plugin is loaded and no cgroup.conf is needed; the node line from `slurmd -C`, so that
# slurmd registers with exactly the CPUs and memory it is configured with and is not drained;
# DefMemPerCPU, as without it a job that gives no --mem takes the node's whole memory; munged
# on its own key and socket (AuthInfo points Slurm at it). docs/farm.md has the list.
#
# Exit codes: 0 done; 1 a daemon did not start or the node did not come up (the reason and the
# log's tail on stderr); 2 bad arguments; 3 Slurm or munge cannot be installed (not root,
# apt-get failed) — ci_test.sh skips on 3 and on 1 from `start`.
set -euo pipefail

die() { echo "local_cluster: $*" >&2; exit 1; }
usage() { echo "usage: $0 start|stop|env [DIR]" >&2; exit 2; }

[[ $# -ge 1 && $# -le 2 ]] || usage
cmd="$1"
dir="${2:-${NEUMANN_SLURM_DIR:-/tmp/neumann-slurm}}"
case "$cmd" in start | stop | env) ;; *) usage ;; esac
[[ "$dir" == /* ]] || { echo "local_cluster: DIR must be absolute: $dir" >&2; exit 2; }
# A UNIX socket path is at most 107 bytes; munge's lives in DIR.
((${#dir} <= 80)) || { echo "local_cluster: DIR too long for a socket path (${#dir} > 80): $dir" >&2; exit 2; }

# Ports well away from Slurm's defaults (6817/6818), so that a system Slurm is not disturbed.
ctld_port="${NEUMANN_SLURM_CTLD_PORT:-16817}"
slurmd_port="${NEUMANN_SLURM_SLURMD_PORT:-16818}"
conf="$dir/etc/slurm.conf"
socket="$dir/munge/munge.socket"
start_timeout="${NEUMANN_SLURM_START_TIMEOUT:-60}"
sched_params="${NEUMANN_SLURM_SCHED_PARAMS-batch_sched_delay=0}"

# proc_alive PID NAME: PID runs a program called NAME (so that a pid the kernel gave to another
# process since is never signalled).
proc_alive() {
    [[ "$(cat "/proc/$1/comm" 2>/dev/null)" == "$2" ]] || return 1
    # A daemon that exited but is not reaped yet is gone: its main thread is a zombie (Z) and it
    # has no other thread (a process whose main thread has exited while others run shows Z too).
    [[ "$(awk '{print $3}' "/proc/$1/stat" 2>/dev/null)" != Z ]] && return 0
    local tasks=("/proc/$1/task"/*)
    ((${#tasks[@]} > 1))
}

# pid_alive PIDFILE NAME: the pid in PIDFILE is alive and runs NAME.
pid_alive() {
    local pid
    [[ -s "$1" ]] || return 1
    pid="$(<"$1")"
    [[ "$pid" =~ ^[0-9]+$ ]] && proc_alive "$pid" "$2"
}

# stop_daemon PIDFILE NAME: SIGTERM, wait up to 10 s, then SIGKILL. The pid is read once:
# slurmd removes its pid file on SIGTERM, and may take seconds more to exit (while it is still
# trying to register with a controller that is gone).
stop_daemon() {
    local pid i
    if ! pid_alive "$1" "$2"; then
        rm -f "$1"
        return 0
    fi
    pid="$(<"$1")"
    kill -TERM "$pid" 2>/dev/null || true
    for ((i = 0; i < 100; i++)); do
        proc_alive "$pid" "$2" || break
        sleep 0.1
    done
    if proc_alive "$pid" "$2"; then
        echo "local_cluster: $2 ($pid) ignored SIGTERM for 10 s; killing it" >&2
        kill -KILL "$pid" 2>/dev/null || true
        for ((i = 0; i < 50; i++)); do
            proc_alive "$pid" "$2" || break
            sleep 0.1
        done
    fi
    rm -f "$1"
}

print_env() {
    printf 'export SLURM_CONF=%q\n' "$conf"
}

log_tail() {
    local f
    for f in "$@"; do
        [[ -s "$f" ]] && { echo "--- tail of $f" >&2; tail -n 15 "$f" >&2; }
    done
    return 0
}

if [[ "$cmd" == env ]]; then
    if [[ ! -f "$conf" ]] || ! pid_alive "$dir/run/slurmctld.pid" slurmctld; then
        die "no local cluster running in $dir"
    fi
    print_env
    exit 0
fi

# Stops what `start` started in DIR: our jobs first (their steps would outlive slurmd), then the
# daemons, newest first, each by its pid file.
stop_cluster() {
    if [[ -f "$conf" ]] && pid_alive "$dir/run/slurmctld.pid" slurmctld; then
        SLURM_CONF="$conf" scancel --quiet --full --user="$(id -un)" 2>/dev/null || true
        # squeue lists pending, running and completing jobs by default; wait up to 15 s.
        local i
        for ((i = 0; i < 30; i++)); do
            [[ -z "$(SLURM_CONF="$conf" squeue --noheader --format=%i 2>/dev/null)" ]] && break
            sleep 0.5
        done
    fi
    stop_daemon "$dir/run/slurmd.pid" slurmd
    stop_daemon "$dir/run/slurmctld.pid" slurmctld
    stop_daemon "$dir/run/munged.pid" munged
}

if [[ "$cmd" == stop ]]; then
    stop_cluster
    echo "local_cluster: stopped ($dir)" >&2
    exit 0
fi

# ---- start ----
[[ "$(id -u)" == 0 ]] || { echo "local_cluster: must run as root (apt-get; slurmd starts jobs as their user)" >&2; exit 3; }

need=()
for prog in slurmctld:slurmctld slurmd:slurmd sbatch:slurm-client munged:munge mungekey:munge; do
    command -v "${prog%%:*}" >/dev/null 2>&1 || need+=("${prog#*:}")
done
if ((${#need[@]})); then
    mapfile -t need < <(printf '%s\n' "${need[@]}" | sort -u)
    echo "local_cluster: installing ${need[*]} with apt-get" >&2
    mkdir -p "$dir"
    apt_log="$dir/apt.log"
    export DEBIAN_FRONTEND=noninteractive
    # The packages' own services (on /etc/slurm, /run/munge) must not start: a policy-rc.d that
    # denies every start, for the time of the install, unless the system already has one.
    policy=/usr/sbin/policy-rc.d
    own_policy=0
    if [[ ! -e "$policy" ]]; then
        printf '#!/bin/sh\n# tools/slurm/local_cluster.sh, during apt-get install\nexit 101\n' >"$policy"
        chmod 755 "$policy"
        own_policy=1
    fi
    # The package lists may be missing or stale: update once if the first attempt fails.
    ok=0
    if apt-get install -y --no-install-recommends -q "${need[@]}" >"$apt_log" 2>&1; then
        ok=1
    elif apt-get update -q >>"$apt_log" 2>&1 &&
        apt-get install -y --no-install-recommends -q "${need[@]}" >>"$apt_log" 2>&1; then
        ok=1
    fi
    ((own_policy)) && rm -f "$policy"
    if ((!ok)); then
        tail -n 5 "$apt_log" >&2
        echo "local_cluster: apt-get install ${need[*]} failed (log: $apt_log)" >&2
        exit 3
    fi
    for prog in slurmctld slurmd sbatch munged mungekey; do
        command -v "$prog" >/dev/null 2>&1 ||
            { echo "local_cluster: $prog still not on PATH after apt-get install" >&2; exit 3; }
    done
fi

if pid_alive "$dir/run/slurmctld.pid" slurmctld; then
    die "a local cluster is already running in $dir (stop it first)"
fi
mkdir -p "$dir"/{etc,munge,run,log,state,spool}
# A start that fails stops whatever it started.
trap 'rc=$?; if ((rc)); then stop_cluster; fi' EXIT
# The logs of an earlier cluster in DIR are kept one generation back.
for f in "$dir"/log/*.log; do [[ -f "$f" ]] && mv -f "$f" "$f.old"; done
# munged refuses a key or socket directory others can write to.
chmod 755 "$dir/munge"
chmod 755 "$dir" "$dir/etc"

if [[ ! -s "$dir/munge/munge.key" ]]; then
    mungekey --create --keyfile="$dir/munge/munge.key" --bits=1024
fi
chmod 600 "$dir/munge/munge.key"

if ! pid_alive "$dir/run/munged.pid" munged; then
    # --force: start even where a parent directory's permissions are looser than munged wants
    # (a TMPDIR without the sticky bit); the key and socket directories are ours alone anyway.
    munged --force --key-file="$dir/munge/munge.key" --socket="$socket" \
        --pid-file="$dir/run/munged.pid" --log-file="$dir/log/munged.log" \
        --seed-file="$dir/munge/munged.seed" ||
        { log_tail "$dir/log/munged.log"; die "munged did not start"; }
fi
for ((i = 0; i < 50; i++)); do [[ -S "$socket" ]] && break; sleep 0.1; done
[[ -S "$socket" ]] || { log_tail "$dir/log/munged.log"; die "munged started but made no socket $socket"; }

# This machine as one node, as slurmd itself sees it (CPUs, sockets, cores, threads, memory).
host="$(hostname -s)"
node_hw="$(slurmd -C 2>/dev/null | head -n 1)" || true
[[ "$node_hw" == NodeName=* ]] || die "slurmd -C did not describe this machine: ${node_hw:-nothing}"
node_hw="$(sed -E 's/^NodeName=[^ ]+ //' <<<"$node_hw")"
cpus="$(sed -nE 's/.*CPUs=([0-9]+).*/\1/p' <<<"$node_hw")"
mem="$(sed -nE 's/.*RealMemory=([0-9]+).*/\1/p' <<<"$node_hw")"
[[ -n "$cpus" && -n "$mem" ]] || die "no CPUs or RealMemory in slurmd -C: $node_hw"
def_mem=$((mem / cpus))
sched_line="# SchedulerParameters: Slurm's defaults"
[[ -n "$sched_params" ]] && sched_line="SchedulerParameters=$sched_params"

cat >"$conf" <<EOF
# Written by tools/slurm/local_cluster.sh: a one-node cluster on $host, everything under $dir.
ClusterName=neumann-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups: nothing to load, nothing that needs a writable cgroup tree.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SwitchType=switch/none
# CPUs and memory are consumable, so that --cpus-per-task and --mem decide how many tasks share
# the node, as on a real cluster.
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
# Without it a job that gives no --mem takes the whole node's memory and runs alone.
DefMemPerCPU=$def_mem
SchedulerType=sched/backfill
$sched_line
ReturnToService=2
# Finished jobs stay visible to scontrol for 10 minutes.
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 NodeHostname=$host $node_hw State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

export SLURM_CONF="$conf"
# -c: clear the state an earlier cluster left in DIR (its jobs went with its daemons).
slurmctld -c || { log_tail "$dir/log/slurmctld.log"; die "slurmctld did not start"; }
slurmd -N "$host" || { log_tail "$dir/log/slurmd.log"; die "slurmd did not start"; }

# Wait until the node is idle (or mixed/allocated: up and taking jobs). A daemon that dies
# fails the start at once; a sinfo that cannot reach the controller is cut short.
state=""
deadline=$((SECONDS + start_timeout))
while :; do
    for d in slurmctld slurmd; do
        # The pid file appears a moment after the daemon forks.
        if [[ -s "$dir/run/$d.pid" ]] && ! pid_alive "$dir/run/$d.pid" "$d"; then
            log_tail "$dir/log/$d.log"
            die "$d exited while starting (logs in $dir/log)"
        fi
    done
    state="$(timeout 5 sinfo --noheader --nodes="$host" --format=%T 2>/dev/null | head -n 1)" || true
    case "$state" in idle* | mixed* | allocated*) break ;; esac
    if ((SECONDS >= deadline)); then
        log_tail "$dir/log/slurmctld.log" "$dir/log/slurmd.log"
        die "node $host not idle after ${start_timeout} s (state: ${state:-none}; logs in $dir/log)"
    fi
    sleep 0.5
done
echo "local_cluster: node $host $state ($node_hw) in $dir" >&2
trap - EXIT
print_env
