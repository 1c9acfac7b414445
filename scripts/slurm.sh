#!/usr/bin/env bash
# A real one-node Slurm cluster on this machine, for the sweep tests
# (../shared/reference/SLURM.md): `scripts/slurm.sh up` installs slurm-wlm and
# munge when missing (as root), writes /etc/slurm/slurm.conf for this host,
# starts munged, slurmctld and slurmd and waits for the node to be idle;
# `scripts/slurm.sh down` stops them by their pid files.
set -euo pipefail

up() {
    if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
        echo "slurm.sh: installing slurm-wlm and munge"
        apt-get update -qq >/dev/null
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
    fi
    host=$(hostname -s)
    cpus=$(nproc)
    mem=$(awk '/MemTotal/ {printf "%d", $2 / 1024 * 0.9}' /proc/meminfo)
    for d in /run/munge /var/log/munge /var/lib/munge /etc/munge; do
        mkdir -p "$d"
        chown munge:munge "$d"
    done
    chmod 0700 /etc/munge /var/log/munge /var/lib/munge
    chmod 0755 /run/munge
    if [ ! -s /etc/munge/munge.key ]; then
        dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
    fi
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
    if ! pgrep -x munged >/dev/null; then
        su -s /bin/sh munge -c munged
    fi
    munge -n | unmunge | grep -q "STATUS: *Success" || { echo "slurm.sh: munge does not work" >&2; exit 1; }
    mkdir -p /etc/slurm /var/spool/slurmd /var/spool/slurmctld /var/log/slurm
    cat > /etc/slurm/slurm.conf <<CONF
ClusterName=local
SlurmctldHost=$host
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
SlurmUser=root
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmdSpoolDir=/var/spool/slurmd
StateSaveLocation=/var/spool/slurmctld
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
MinJobAge=3600
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    if ! pgrep -x slurmctld >/dev/null; then slurmctld; fi
    if ! pgrep -x slurmd >/dev/null; then slurmd; fi
    for _ in $(seq 60); do
        state=$(sinfo -h -o %T 2>/dev/null | head -1 || true)
        case "$state" in
            idle|mixed|allocated) echo "slurm.sh: node $host $state ($cpus CPUs, $mem MB)"; return 0 ;;
            down*|drain*) scontrol update nodename="$host" state=resume >/dev/null 2>&1 || true ;;
        esac
        sleep 1
    done
    echo "slurm.sh: the node did not become idle: $(sinfo 2>&1)" >&2
    exit 1
}

down() {
    for f in /run/slurmd.pid /run/slurmctld.pid; do
        if [ -s "$f" ]; then kill "$(cat "$f")" 2>/dev/null || true; fi
    done
    echo "slurm.sh: stopped slurmd and slurmctld"
}

case "${1:-}" in
    up) up ;;
    down) down ;;
    *) echo "usage: scripts/slurm.sh up|down" >&2; exit 2 ;;
esac
