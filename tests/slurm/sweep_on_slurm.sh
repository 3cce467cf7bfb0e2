#!/usr/bin/env bash
# A sweep through a real one-node Slurm cluster gives the same bits as a local sweep.
#
# Starts munged, slurmctld and slurmd (as root, no systemd; the cluster's configuration and
# state live in a temporary folder, named to the daemons through SLURM_CONF), then:
#   1. runs examples/sweeps/lhs_quick.toml (a 16-sample Latin hypercube over boulder
#      diameter and impact offset) locally;
#   2. submits the same file with `ringnet sweep --slurm`, waits, collects, and compares
#      sweep.csv byte for byte (digests included);
#   3. removes one finished run, checks that `collect` names it as missing, resubmits just
#      that run with `collect --resubmit`, and compares again.
# Stops the daemons it started, by their PIDs, however it ends.
#
# Usage: tests/slurm/sweep_on_slurm.sh [path/to/ringnet]   (needs slurm-wlm and munge)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
RINGNET="$(realpath "${1:-target/release/ringnet}")"
SWEEP=examples/sweeps/lhs_quick.toml

for tool in munged slurmctld slurmd sbatch squeue; do
  command -v "$tool" >/dev/null || { echo "error: $tool not found (apt-get install slurm-wlm munge)"; exit 1; }
done
[ "$(id -u)" -eq 0 ] || { echo "error: the one-node cluster is started as root"; exit 1; }

work="$(mktemp -d "${TMPDIR:-/tmp}/ringnet-slurm.XXXXXX")"
pids=()
finish() {
  local status=$?
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  if [ "$status" -ne 0 ] && [ -d "$work/log" ]; then tail -n 20 "$work/log/"*; fi
  rm -rf "$work"
}
trap finish EXIT

# munge: the authentication daemon Slurm needs (its key is made once, if missing).
mkdir -p /etc/munge /var/log/munge /run/munge /var/lib/munge
[ -f /etc/munge/munge.key ] || dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
chown -R munge:munge /etc/munge /var/log/munge /run/munge /var/lib/munge
chmod 400 /etc/munge/munge.key
if ! pgrep -x munged >/dev/null; then
  # setpriv executes munged in its own process, so $! is munged's PID.
  setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged --foreground \
    > "$work/munged.log" 2>&1 &
  pids+=($!)
  for _ in $(seq 50); do [ -S /run/munge/munge.socket.2 ] && break; sleep 0.1; done
fi

H=$(hostname -s)
mkdir -p "$work/ctld" "$work/d" "$work/log"
export SLURM_CONF="$work/slurm.conf"
cat > "$SLURM_CONF" <<EOF
ClusterName=ringnet-ci
SlurmctldHost=$H
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=$work/ctld
SlurmdSpoolDir=$work/d
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
NodeName=$H CPUs=$(nproc) RealMemory=$(( $(free -m | awk '/Mem:/{print $2}') - 1024 )) State=UNKNOWN
PartitionName=debug Nodes=$H Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -f "$SLURM_CONF" > "$work/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" > "$work/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  sinfo -h -o '%T' 2>/dev/null | grep -q idle && break
  sleep 0.2
done
sinfo -h -o '%T' | grep -q idle || { echo "error: the Slurm node did not come up"; cat "$work/log/"*; exit 1; }
echo "one-node Slurm cluster up: $(sinfo -h -o '%P %a %D %T')"

echo "== local sweep"
"$RINGNET" -q sweep "$SWEEP" --out "$work/local"
echo "== Slurm sweep"
"$RINGNET" -q sweep "$SWEEP" --out "$work/slurm" --slurm --partition debug --time 10:00
"$RINGNET" -q sweep collect "$work/slurm" --wait --wait-timeout 900
cmp "$work/local/sweep.csv" "$work/slurm/sweep.csv"
rows=$(($(wc -l < "$work/slurm/sweep.csv") - 1))
[ "$rows" -eq 16 ] || { echo "error: sweep.csv has $rows rows, not 16"; exit 1; }
echo "sweep.csv of 16 runs: identical, local and through Slurm"

echo "== a missing run is named and resubmitted alone"
victim=$(ls -d "$work/slurm"/run_0005_*)
rm -rf "$victim"
if "$RINGNET" -q sweep collect "$work/slurm" > "$work/collect.txt"; then
  echo "error: collect succeeded with a run missing"; exit 1
fi
grep -q "missing (not run, still running or interrupted): 5$" "$work/collect.txt" \
  || { echo "error: collect did not name run 5:"; cat "$work/collect.txt"; exit 1; }
touch "$work/marker"
sleep 1
"$RINGNET" -q sweep collect "$work/slurm" --resubmit > /dev/null || true
"$RINGNET" -q sweep collect "$work/slurm" --wait --wait-timeout 600
cmp "$work/local/sweep.csv" "$work/slurm/sweep.csv"
# Only task 5 ran again: its log is the only one written since the resubmission.
newer=$(find "$work/slurm/slurm" -name 'task-*.out' -newer "$work/marker" -printf '%f\n' | sort | tr '\n' ' ')
[ "$newer" = "task-5.out " ] || { echo "error: the resubmission ran tasks: $newer"; exit 1; }
[ "$(wc -l < "$work/slurm/slurm/jobs.txt")" -eq 2 ] || { echo "error: expected two submitted jobs"; exit 1; }
echo "resubmitted run 5 alone; sweep.csv identical again"
echo "slurm sweep test: passed"
