#!/usr/bin/env bash
# Stops the daemons that .ci/slurm-up.sh DIR started, by the pids in their pid files (slurmd, slurmctld,
# munged, in that order), and waits until each has exited.
set -uo pipefail
DIR=${1:?usage: .ci/slurm-down.sh DIR}
for name in slurmd slurmctld munged; do
  pidfile="$DIR/$name.pid"
  [ -f "$pidfile" ] || continue
  pid=$(cat "$pidfile")
  if [ -n "$pid" ] && kill "$pid" 2>/dev/null; then
    for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  fi
  rm -f "$pidfile"
done
