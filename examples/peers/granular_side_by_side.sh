#!/usr/bin/env bash
# Runs the granular chute peer benchmark (N polydisperse spheres, d 4-8 mm, flowing down a 30 degree
# chute with base, side, back and end walls; 20,000 untimed warm-up steps, then 5,000 timed steps,
# dt = 1e-5 s; model in PEERS_DIR/granular/README.md) in LAMMPS and ringnet, and in Yade if YADE=1,
# one after the other per N, single thread each, and prints one table per N: us/step, steps/s,
# particle-steps/s, mean touching contacts over the timed run and mean speed at the end, then
# ringnet/LAMMPS ratios.
#
# usage: examples/peers/granular_side_by_side.sh [PEERS_DIR] [WORK_DIR]
#   PEERS_DIR  the peers' scripts (default ../shared/peers, beside the project folder)
#   WORK_DIR   scratch folder for data files and logs (default: a new temporary folder)
# environment:
#   NS="5000 20000 40000"  particle counts to run
#   VENV=.venv-lammps      venv with `pip install "lammps[mpi]"` (its bin/lmp is used)
#   RINGNET=target/release/ringnet (under the repo root)   REPEATS=3 (ringnet bench repeats, median)
#   YADE=1                 also run Yade (slow: about 9 min at N = 20,000 and 20 min at 40,000)
#   WARM=20000 TIMED=5000  peer step counts; change them only to smoke-test this script, since
#                          ringnet's granular_chute_N scenarios have the protocol's counts built in
# needs: python3, a venv with `pip install "lammps[mpi]"` at $VENV, a release build of ringnet
#   (cargo build --release) with the granular_chute_<N> bench scenarios, and for YADE=1 yade
#   (Debian: apt-get install yade).
# LAMMPS: 1 rank, OMP_NUM_THREADS=1; its time is the 'Loop time' of the timed run (the last one in
# the log), its touching contacts the mean of the v_ntouch thermo column over the timed run (6
# samples, every 1,000 steps) and its mean speed the RESULT_LAMMPS line's vmean_end. ringnet's values
# are steps_per_s, node_steps_per_s, active_contacts and mean_speed_mps from `bench --json`.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
PEERS="$(realpath -m "${1:-$ROOT/../shared/peers}")"
WORK="$(realpath -m "${2:-$(mktemp -d)}")"
VENV="$(realpath -m "${VENV:-.venv-lammps}")"
NS="${NS:-5000 20000 40000}"
WARM="${WARM:-20000}"
TIMED="${TIMED:-5000}"
REPEATS="${REPEATS:-3}"
RINGNET="${RINGNET:-$ROOT/target/release/ringnet}"
YADE="${YADE:-0}"
export OMP_NUM_THREADS=1
CHUTE="$PEERS/granular"
LMP="$VENV/bin/lmp"
[ -x "$LMP" ] || { echo "no LAMMPS at $LMP (set VENV to a venv with lammps[mpi])" >&2; exit 1; }
[ -x "$RINGNET" ] || { echo "no ringnet at $RINGNET (cargo build --release, or set RINGNET)" >&2; exit 1; }
[ -f "$CHUTE/lammps_chute.in" ] || { echo "no $CHUTE/lammps_chute.in (check PEERS_DIR)" >&2; exit 1; }
mkdir -p "$WORK"
RES="$WORK/results.tsv"
: > "$RES"

# One helper for parsing the three engines' outputs into $RES and printing the tables.
PARSE="$WORK/granular_parse.py"
cat > "$PARSE" <<'PY'
import json, re, sys

def add(res, n, engine, sps, psps, touch, vmean):
    with open(res, "a") as f:
        f.write("%d\t%s\t%.9g\t%.9g\t%.9g\t%.9g\n" % (n, engine, sps, psps, touch, vmean))

def lammps(res, log, n):
    s = open(log).read()
    loops = re.findall(r"^Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", s, re.M)
    if len(loops) < 2:
        sys.exit("%s: expected 2 'Loop time' lines (warm-up, timed run), found %d" % (log, len(loops)))
    t, steps = float(loops[-1][0]), int(loops[-1][1])
    m = re.search(r"^RESULT_LAMMPS (.*)$", s, re.M)
    if not m:
        sys.exit("%s: no RESULT_LAMMPS line" % log)
    d = dict(kv.split("=", 1) for kv in m.group(1).split())
    # the timed run's thermo block: from the last 'Step ...' header to the last 'Loop time' line
    lines = s[:s.rindex("\nLoop time")].splitlines()
    hdr = max(i for i, l in enumerate(lines) if l.split()[:1] == ["Step"])
    cols = lines[hdr].split()
    k = cols.index("v_ntouch")
    samp = [float(l.split()[k]) for l in lines[hdr + 1:]
            if len(l.split()) == len(cols) and l.split()[0].isdigit()]
    if not samp:
        sys.exit("%s: no thermo samples in the timed run" % log)
    add(res, n, "lammps", steps / t, n * steps / t, sum(samp) / len(samp), float(d["vmean_end"]))

def yade(res, log, n):
    m = re.search(r"^RESULT_YADE (.*)$", open(log).read(), re.M)
    if not m:
        sys.exit("%s: no RESULT_YADE line" % log)
    d = dict(kv.split("=", 1) for kv in m.group(1).split())
    add(res, n, "yade", float(d["steps_per_s"]), float(d["particle_steps_per_s"]),
        float(d["touch_mean"]), float(d["vmean_end"]))

def ringnet(res, path, n):
    r = json.load(open(path))[0]
    keys = ("steps_per_s", "node_steps_per_s", "active_contacts", "mean_speed_mps")
    miss = [k for k in keys if k not in r]
    if miss:
        sys.exit("%s: missing keys %s" % (path, ", ".join(miss)))
    add(res, n, "ringnet", *(float(r[k]) for k in keys))

def rows(res):
    out = {}
    for l in open(res):
        f = l.rstrip("\n").split("\t")
        out.setdefault(int(f[0]), {})[f[1]] = [float(x) for x in f[2:]]
    return out

def rel(a, b):
    return 100.0 * (a - b) / b if b else float("nan")

def table(res, n):
    r = rows(res).get(n, {})
    print("N = %d" % n)
    print("%-8s %11s %10s %17s %15s %13s" % ("engine", "us/step", "steps/s", "particle-steps/s",
                                            "mean touching", "mean speed"))
    for e in ("yade", "lammps", "ringnet"):
        if e in r:
            sps, psps, touch, v = r[e]
            print("%-8s %11.1f %10.1f %17.4g %15.1f %11.4f m/s" % (e, 1e6 / sps, sps, psps, touch, v))
    for e in ("ringnet", "yade"):
        if e in r and "lammps" in r:
            a, b = r[e], r["lammps"]
            print("%s/lammps: particle-steps/s x%.3g, touching contacts %+.1f %%, mean speed %+.2f %%"
                  % (e, a[1] / b[1], rel(a[2], b[2]), rel(a[3], b[3])))
    print()

def summary(res):
    print("ringnet vs LAMMPS (ratio of particle-steps/s; relative differences of the physics)")
    print("%-7s %22s %24s %18s" % ("N", "ringnet/lammps speed", "touching contacts diff", "mean speed diff"))
    for n, r in sorted(rows(res).items()):
        if "ringnet" in r and "lammps" in r:
            a, b = r["ringnet"], r["lammps"]
            print("%-7d %21.3gx %22.1f %% %16.2f %%" % (n, a[1] / b[1], rel(a[2], b[2]), rel(a[3], b[3])))

cmd, res = sys.argv[1], sys.argv[2]
if cmd == "summary":
    summary(res)
elif cmd == "table":
    table(res, int(sys.argv[3]))
else:
    {"lammps": lammps, "yade": yade, "ringnet": ringnet}[cmd](res, sys.argv[3], int(sys.argv[4]))
PY

echo "logs in $WORK; load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "LAMMPS: $("$LMP" -h | sed -n '2p' | sed 's/^ *//')"
if [ "$YADE" = 1 ]; then echo "Yade: $(yade --version 2>&1 | head -1)"; fi
echo "peer steps: $WARM warm-up + $TIMED timed; ringnet: bench --repeats $REPEATS (median)"
echo
for N in $NS; do
  (cd "$WORK" && python3 "$CHUTE/gen_chute.py" "$N" . > "gen_$N.log")
  # LAMMPS: 1 rank, 1 thread; the timed run is the second `run` of the input.
  (cd "$WORK" && "$LMP" -var N "$N" -var WARM "$WARM" -var TIMED "$TIMED" \
     -in "$CHUTE/lammps_chute.in" -log "lammps_$N.log" -screen none)
  python3 "$PARSE" lammps "$RES" "$WORK/lammps_$N.log" "$N"
  # Yade (optional, slow): its script times the O.run() calls of the timed part only.
  if [ "$YADE" = 1 ]; then
    (cd "$WORK" && CHUTE_DIR="$CHUTE" yade -j1 -n -x "$CHUTE/yade_chute.py" "$N" "$WARM" "$TIMED" \
       > "yade_$N.log" 2>&1)
    python3 "$PARSE" yade "$RES" "$WORK/yade_$N.log" "$N"
  fi
  # ringnet: median of $REPEATS repeats of the same scenario.
  "$RINGNET" bench --json --repeats "$REPEATS" --scenario "granular_chute_$N" > "$WORK/ringnet_$N.json"
  python3 "$PARSE" ringnet "$RES" "$WORK/ringnet_$N.json" "$N"
  python3 "$PARSE" table "$RES" "$N"
done
python3 "$PARSE" summary "$RES"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
