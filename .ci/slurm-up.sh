#!/usr/bin/env bash
# Starts a one-node Slurm (munged, slurmctld, slurmd) whose configuration, state, spool, pid and log files all
# live under the folder DIR given as the only argument (created if needed), for the tests that submit studies
# to a real Slurm (tests/study_slurm*.rs). Needs Debian's slurm-wlm and munge (apt-get install -y slurm-wlm
# munge) and root (SlurmUser=root). On success it prints the line to evaluate in the calling shell:
#   export SLURM_CONF=DIR/slurm.conf
# and leaves the daemons running; .ci/slurm-down.sh DIR stops them by the pids recorded in DIR/*.pid.
# Ports: SLURMCTLD_PORT (default 6817) and SLURMD_PORT (default 6818).
set -euo pipefail
DIR=${1:?usage: .ci/slurm-up.sh DIR}
mkdir -p "$DIR"
DIR=$(cd "$DIR" && pwd)
chmod 0700 "$DIR"
for tool in munged mungekey slurmctld slurmd sinfo; do
  command -v "$tool" >/dev/null 2>&1 || PATH="$PATH:/usr/sbin"
  command -v "$tool" >/dev/null 2>&1 \
    || { echo "FATAL: $tool not found (apt-get install -y slurm-wlm munge)" >&2; exit 1; }
done
HOST=$(hostname -s)
CPUS=2
# RealMemory above the machine's drains the node; 90 % of MemTotal (MB) is always accepted.
MEM_MB=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
mkdir -p "$DIR/munge" "$DIR/state" "$DIR/spool" "$DIR/log"
chmod 0700 "$DIR/munge"

[ -f "$DIR/munge/munge.key" ] || mungekey --create --keyfile="$DIR/munge/munge.key"
chmod 0600 "$DIR/munge/munge.key"
munged --force --key-file="$DIR/munge/munge.key" --socket="$DIR/munge/munge.socket.2" \
  --pid-file="$DIR/munged.pid" --log-file="$DIR/log/munged.log" --seed-file="$DIR/munge/munged.seed"

cat > "$DIR/slurm.conf" <<CONF
ClusterName=czfemci
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
SlurmctldPort=${SLURMCTLD_PORT:-6817}
SlurmdPort=${SLURMD_PORT:-6818}
AuthType=auth/munge
AuthInfo=socket=$DIR/munge/munge.socket.2
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
# Without it a job that gives no --mem is allotted the whole node's memory, and array tasks run one at a time.
DefMemPerCPU=1024
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$DIR/slurm.conf"

# -c: start without the state of an earlier instance in the same folder.
slurmctld -c -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"

# Wait (up to 60 s) until the node is idle.
for _ in $(seq 1 120); do
  state=$(sinfo -h -n "$HOST" -o %T 2>/dev/null || true)
  [ "$state" = "idle" ] && break
  sleep 0.5
done
if [ "$state" != "idle" ]; then
  echo "FATAL: the Slurm node $HOST is '${state:-unreachable}', not idle, after 60 s; logs in $DIR/log" >&2
  tail -n 20 "$DIR/log/slurmctld.log" "$DIR/log/slurmd.log" >&2 || true
  exit 1
fi
echo "export SLURM_CONF=$SLURM_CONF"
