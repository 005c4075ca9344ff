#!/bin/bash
# A one-node Slurm on this host, for tests/slurm.rs: everything (config, state, logs, munge
# socket) under DIR, on ports of its own, so a machine's own Slurm (if any) is not touched.
# Needs root and Debian's slurm-wlm and munge (apt-get install -y slurm-wlm munge).
#
#   benchmarks/slurm/local-cluster.sh start DIR CTLD_PORT SLURMD_PORT   # then SLURM_CONF=DIR/slurm.conf
#   benchmarks/slurm/local-cluster.sh stop DIR
set -euo pipefail
cmd=$1 dir=$2
case $cmd in
start)
    ctld_port=$3 d_port=$4
    for b in munged munge slurmctld slurmd sbatch scontrol; do
        command -v "$b" >/dev/null || { echo "$b not found (apt-get install -y slurm-wlm munge)" >&2; exit 3; }
    done
    [ "$(id -u)" = 0 ] || { echo "slurmd needs root" >&2; exit 3; }
    host=$(hostname -s)
    mkdir -p "$dir/munge" "$dir/state" "$dir/spool"
    chmod 700 "$dir/munge"
    key=/etc/munge/munge.key
    if [ ! -s "$key" ]; then
        key=$dir/munge/munge.key
        head -c 1024 /dev/urandom >"$key"
        chmod 400 "$key"
    fi
    munged --force --socket="$dir/munge/sock" --key-file="$key" --log-file="$dir/munge/log" \
        --pid-file="$dir/munge/pid" --seed-file="$dir/munge/seed"
    cat >"$dir/slurm.conf" <<CONF
ClusterName=fogbench
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/sock
CredType=cred/munge
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
KillWait=5
MinJobAge=600
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF=$dir/slurm.conf
    slurmctld -f "$SLURM_CONF"
    slurmd -f "$SLURM_CONF"
    for _ in $(seq 100); do
        if sinfo -h -o %t 2>/dev/null | grep -qx idle; then
            exit 0
        fi
        sleep 0.2
    done
    echo "the node did not come up; logs in $dir" >&2
    exit 1
    ;;
stop)
    # Only the daemons this script started, by their pid files.
    for p in slurmd.pid slurmctld.pid munge/pid; do
        if [ -s "$dir/$p" ]; then
            kill "$(cat "$dir/$p")" 2>/dev/null || true
        fi
    done
    ;;
*)
    echo "usage: $0 start DIR CTLD_PORT SLURMD_PORT | stop DIR" >&2
    exit 2
    ;;
esac
