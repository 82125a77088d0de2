#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for the tests of `snn4hrl experiment --backend
# slurm`: munge on a private socket, slurmctld and slurmd on localhost ports 16817/16818, 2 CPUs
# (or `nproc`), every file (config, state, spool, logs) under DIR.
#
#   scripts/slurm-cluster.sh start DIR   install Slurm and munge if missing (Debian packages,
#                                        as root), write DIR/slurm.conf, start the daemons and
#                                        wait until the node is idle
#   scripts/slurm-cluster.sh stop DIR    stop them
#
# Clients find the cluster with `export SLURM_CONF=DIR/slurm.conf`.
set -euo pipefail
cmd="${1:?usage: slurm-cluster.sh start|stop DIR}"
dir="$(mkdir -p "${2:?usage: slurm-cluster.sh start|stop DIR}" && cd "$2" && pwd)"
export SLURM_CONF="$dir/slurm.conf"

stop() {
  if [ -f "$SLURM_CONF" ]; then scontrol shutdown >/dev/null 2>&1 || true; fi
  for f in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
    if [ -f "$f" ]; then kill "$(cat "$f")" 2>/dev/null || true; fi
  done
  sleep 1
}

case "$cmd" in
  start)
    if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null \
      || ! command -v sbatch >/dev/null; then
      if [ "$(id -u)" != 0 ]; then
        echo "slurm-cluster: Slurm is not installed; as root: apt-get install slurmctld slurmd slurm-client munge" >&2
        exit 1
      fi
      # A fresh machine may have no package lists yet: fetch them if the install cannot proceed.
      packages=(slurmctld slurmd slurm-client munge)
      if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${packages[@]}" >/dev/null 2>&1; then
        apt-get update -q >/dev/null
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${packages[@]}" >/dev/null
      fi
    fi
    stop
    mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
    chmod 700 "$dir/munge"
    head -c 128 /dev/urandom >"$dir/munge/munge.key"
    chmod 600 "$dir/munge/munge.key"
    munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
      --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed"
    host="$(hostname)"
    cat >"$SLURM_CONF" <<CONF
ClusterName=snn4hrl-test
SlurmctldHost=$host
SlurmUser=$(id -un)
SlurmdUser=$(id -un)
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
InactiveLimit=0
MinJobAge=3600
KillWait=5
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
    slurmctld -c
    slurmd
    for _ in $(seq 60); do
      if sinfo -h -o %T 2>/dev/null | grep -qx idle; then
        echo "slurm-cluster: up ($SLURM_CONF)"
        exit 0
      fi
      sleep 0.5
    done
    echo "slurm-cluster: the node did not come up; see $dir/slurmctld.log and $dir/slurmd.log" >&2
    exit 1
    ;;
  stop)
    stop
    echo "slurm-cluster: stopped"
    ;;
  *)
    echo "usage: slurm-cluster.sh start|stop DIR" >&2
    exit 2
    ;;
esac
