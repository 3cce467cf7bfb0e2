#!/usr/bin/env bash
# Runs the peer benchmark model (28 rings, 4 x 7 net, N = 12, 24, 36 nodes a ring, a 0.6 m
# granite sphere at 8 m/s, 20,000 steps) in Yade, LAMMPS and ringnet, one after the other per
# N, single thread each, and prints one table of interaction-steps per second from that run.
#
# usage: examples/peers/side_by_side.sh [PEERS_DIR] [WORK_DIR]
#   PEERS_DIR  the peers' scripts (default ../shared/peers, beside the project folder)
#   WORK_DIR   scratch folder for logs (default: a new temporary folder)
# needs: yade (Debian: apt-get install yade), a venv with `pip install "lammps[mpi]"` at
#   $VENV (default .venv-lammps), and a release build of ringnet (cargo build --release).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
PEERS="$(realpath -m "${1:-$ROOT/../shared/peers}")"
WORK="$(realpath -m "${2:-$(mktemp -d)}")"
VENV="$(realpath -m "${VENV:-.venv-lammps}")"
STEPS="${STEPS:-20000}"
RINGNET="${RINGNET:-$ROOT/target/release/ringnet}"
export OMP_NUM_THREADS=1
mkdir -p "$WORK"
echo "logs in $WORK; load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-4s %-10s %12s %12s %14s\n' N engine us/step steps/s interaction-st/s
for N in 12 24 36; do
  # Yade: best of the RESULT line's interaction-steps/s (bonds + real contacts).
  (cd "$WORK" && yade -j1 -n -x "$PEERS/yade/ringnet_bench.py" --n "$N" --steps "$STEPS" \
     --monitor-every 1000 > "yade_n$N.log" 2>&1)
  line=$(grep '^RESULT' "$WORK/yade_n$N.log")
  us=$(sed -E 's/.* us_per_step=([^ ]+).*/\1/' <<<"$line")
  sps=$(sed -E 's/.* steps_per_s=([^ ]+).*/\1/' <<<"$line")
  isps=$(sed -E 's/.* interaction_steps_per_s=([^ ]+).*/\1/' <<<"$line")
  printf '%-4s %-10s %12s %12s %14s\n' "$N" yade "$us" "$sps" "$isps"
  # LAMMPS: 1 rank; bonds are its interactions (rates from the loop time, as run_bench.sh).
  (cd "$WORK" && cp "$PEERS/lammps/ringnet.in" . && python3 "$PEERS/lammps/gen_ringnet.py" "$N" . > /dev/null \
     && "$VENV/bin/lmp" -in ringnet.in -var N "$N" -var steps "$STEPS" -var tag np1 \
          -log "lammps_n$N.log" -screen none)
  lt=$(grep '^Loop time' "$WORK/lammps_n$N.log" | awk '{print $4}')
  nb=$(grep -m1 -E '^ *[0-9]+ bonds$' "$WORK/data.ringnet_$N" | awk '{print $1}')
  awk -v t="$lt" -v s="$STEPS" -v b="$nb" -v n="$N" \
    'BEGIN{printf "%-4s %-10s %12.1f %12.1f %14.4g\n", n, "lammps", 1e6*t/s, s/t, b*s/t}'
  # ringnet: median of 3 repeats of the same 20,000 steps.
  "$RINGNET" bench --json --repeats 3 --scenario "peer_n$N" > "$WORK/ringnet_n$N.json"
  python3 - "$WORK/ringnet_n$N.json" "$N" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))[0]
print("%-4s %-10s %12.1f %12.1f %14.4g" % (sys.argv[2], "ringnet", 1e6 / r["steps_per_s"],
      r["steps_per_s"], r["interaction_steps_per_s"]))
PY
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
