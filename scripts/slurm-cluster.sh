#!/usr/bin/env bash
# A real single-node SLURM on loopback, for the tests of `silo sweep --slurm`.
#
#   scripts/slurm-cluster.sh up     install slurm-wlm and munge if missing, start munged,
#                                   slurmctld and slurmd, wait for the node to be idle
#   scripts/slurm-cluster.sh down   cancel every job, then stop exactly the daemons `up` started
#   scripts/slurm-cluster.sh env    print the `export SLURM_CONF=...` the clients need
#
# Everything lives under $SILO_SLURM_DIR (default /tmp/silo-slurm): slurm.conf,
# state, logs, the daemons' PIDs. Needs root (it installs packages and runs
# munged as the `munge` user); works without systemd and without cgroups.
set -euo pipefail

D="${SILO_SLURM_DIR:-${TMPDIR:-/tmp}/silo-slurm}"
CONF="$D/slurm.conf"
export SLURM_CONF="$CONF"

log() { echo "slurm-cluster: $*" >&2; }
die() { log "error: $*"; exit 1; }

as_root() {
    if [ "$(id -u)" = 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
        die "needs root (or sudo) for: $*"
    fi
}

install_packages() {
    if command -v slurmctld >/dev/null && command -v slurmd >/dev/null &&
        command -v sbatch >/dev/null && command -v munged >/dev/null; then
        return
    fi
    log "installing slurm-wlm and munge from Debian"
    # Without systemd the packages' scripts try to start the services: a
    # policy-rc.d exiting 101 forbids that (ours only if there is none).
    local own_policy=""
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\nexit 101\n' | as_root tee /usr/sbin/policy-rc.d >/dev/null
        as_root chmod 755 /usr/sbin/policy-rc.d
        own_policy=1
    fi
    local rc=0
    as_root apt-get update -qq || rc=$?
    if [ "$rc" = 0 ]; then
        as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null || rc=$?
    fi
    if [ -n "$own_policy" ]; then as_root rm -f /usr/sbin/policy-rc.d; fi
    [ "$rc" = 0 ] || die "apt-get failed (exit $rc)"
}

munge_works() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }

start_munge() {
    if munge_works; then
        log "munged already running: using it"
        return
    fi
    # munged refuses to run as root: run it as `munge`, which owns its folders and key.
    as_root mkdir -p /run/munge /var/log/munge /var/lib/munge /etc/munge
    as_root chown munge:munge /run/munge /var/log/munge /var/lib/munge /etc/munge
    as_root chmod 0755 /run/munge
    as_root chmod 0700 /var/log/munge /var/lib/munge /etc/munge
    if ! as_root test -s /etc/munge/munge.key; then
        log "creating a munge key"
        as_root dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
    as_root chown munge:munge /etc/munge/munge.key
    as_root chmod 0400 /etc/munge/munge.key
    # setpriv execs (no fork), so $! is munged itself (sudo relays the signal).
    if [ "$(id -u)" = 0 ]; then
        setpriv --reuid=munge --regid=munge --init-groups munged -F >"$D/munged.out" 2>&1 &
    else
        sudo setpriv --reuid=munge --regid=munge --init-groups munged -F >"$D/munged.out" 2>&1 &
    fi
    echo $! >"$D/munged.pid"
    for _ in $(seq 100); do
        if munge_works; then return; fi
        sleep 0.1
    done
    die "munged did not start: see $D/munged.out and /var/log/munge/munged.log"
}

write_conf() {
    # The node's CPU layout and memory as slurmd sees them, minus its name.
    local layout
    layout="$(slurmd -C | head -n1 | tr ' ' '\n' | grep -v '^NodeName=' | tr '\n' ' ')"
    mkdir -p "$D/state" "$D/spool"
    cat >"$CONF" <<EOF
# Written by scripts/slurm-cluster.sh: a single-node test cluster on loopback.
ClusterName=silotest
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pidfile
SlurmdPidFile=$D/slurmd.pidfile
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$D/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
SchedulerParameters=batch_sched_delay=0
KillWait=5
NodeName=localhost NodeAddr=127.0.0.1 $layout State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

wait_idle() {
    for _ in $(seq 150); do
        if [ "$(sinfo -h -N -o %T 2>/dev/null | head -n1)" = idle ]; then return; fi
        sleep 0.2
    done
    sinfo -N -l >&2 || true
    die "the node did not become idle: see $D/slurmctld.log and $D/slurmd.log"
}

alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

up() {
    if alive "$D/slurmctld.pid" || alive "$D/slurmd.pid"; then
        die "a test cluster is already up in $D: run '$0 down' first"
    fi
    local t0=$SECONDS
    install_packages
    rm -rf "$D"
    mkdir -p "$D"
    start_munge
    write_conf
    slurmctld -D -i -f "$CONF" >"$D/slurmctld.out" 2>&1 &
    echo $! >"$D/slurmctld.pid"
    slurmd -D -N localhost -f "$CONF" >"$D/slurmd.out" 2>&1 &
    echo $! >"$D/slurmd.pid"
    wait_idle
    log "up in $((SECONDS - t0)) s: $(sinfo -h -N -o '%N %T %c CPUs %m MB')"
    log "clients need: export SLURM_CONF=$CONF"
}

stop_pid() {
    local f="$1"
    [ -s "$f" ] || return 0
    local pid
    pid="$(cat "$f")"
    if kill -0 "$pid" 2>/dev/null; then
        as_root kill "$pid" 2>/dev/null || true
        for _ in $(seq 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        if kill -0 "$pid" 2>/dev/null; then as_root kill -9 "$pid" 2>/dev/null || true; fi
    fi
    rm -f "$f"
}

down() {
    [ -d "$D" ] || { log "no test cluster in $D"; return 0; }
    # Cancel every job first: a running job's slurmstepd outlives slurmd.
    if alive "$D/slurmctld.pid"; then
        local jobs
        jobs="$(squeue -h -o %A 2>/dev/null | sort -u | tr '\n' ' ')"
        if [ -n "${jobs// /}" ]; then
            log "cancelling jobs: $jobs"
            # shellcheck disable=SC2086
            scancel $jobs 2>/dev/null || true
            for _ in $(seq 100); do
                [ -z "$(squeue -h -o %A 2>/dev/null)" ] && break
                sleep 0.1
            done
        fi
    fi
    stop_pid "$D/slurmd.pid"
    stop_pid "$D/slurmctld.pid"
    stop_pid "$D/munged.pid"
    log "down"
}

case "${1:-}" in
up) up ;;
down) down ;;
env) echo "export SLURM_CONF=$CONF" ;;
*)
    echo "usage: $0 up|down|env" >&2
    exit 2
    ;;
esac
