#!/usr/bin/env bash
# Time to a global gradnorm of TOL (default 1e-2) with 5 robots: the threads executor and 5 MPI
# ranks (one host, osc sm), in the same run, on CSAIL and sphere2500, RUNS times each; prints every
# run and the medians. Times are from trace.csv (seconds since the team was ready) plus the init
# time. Env: TOL, RATE (--rate; unset: the executors' default), LIMIT (--time-limit, default 60).
# usage: scripts/bench-mpi.sh BUILD_DIR DATASETS_DIR [RUNS=3]
set -euo pipefail
build=$1 datasets=$2 runs=${3:-3}
asapp="$build/apps/asapp"
export OMP_NUM_THREADS=1
mpirun=(mpirun -np 5 --mca osc sm)
[ "$(id -u)" = 0 ] && mpirun+=(--allow-run-as-root)
mpirun+=(--oversubscribe)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# first trace time with gradnorm <= 1e-2 (plus seconds.init), or "-" if never
ttt() {
  /usr/bin/env python3 - "$1" <<'PY'
import csv, json, sys, os
d = sys.argv[1]
init = json.load(open(os.path.join(d, "summary.json")))["seconds"]["init"]
for row in csv.DictReader(open(os.path.join(d, "trace.csv"))):
    if float(row["gradnorm"]) <= float(os.environ.get("TOL", "1e-2")):
        print(f"{float(row['time_s']) + init:.3f}"); break
else:
    print("-")
PY
}
for g in CSAIL sphere2500; do
  t_threads=() t_mpi=()
  for k in $(seq "$runs"); do
    common=("$datasets/$g.g2o" --robots 5 --grad-tol 1e-4 --time-limit "${LIMIT:-60}" ${RATE:+--rate "$RATE"}
            --trace-period 0.02 --quiet)
    "$asapp" solve "${common[@]}" --transport threads --out "$out/threads"
    "${mpirun[@]}" "$asapp" solve "${common[@]}" --transport mpi --out "$out/mpi"
    a=$(ttt "$out/threads") b=$(ttt "$out/mpi")
    echo "$g run $k: time to gradnorm ${TOL:-1e-2}: threads $a s, mpi $b s"
    t_threads+=("$a") t_mpi+=("$b")
  done
  /usr/bin/env python3 - "$g" "${t_threads[*]}" "${t_mpi[*]}" <<'PY'
import os, statistics, sys
g, a, b = sys.argv[1], sys.argv[2].split(), sys.argv[3].split()
num = lambda xs: [float(x) for x in xs if x != "-"]
ma, mb = statistics.median(num(a) or [float("nan")]), statistics.median(num(b) or [float("nan")])
print(f"{g}: median time to gradnorm {os.environ.get('TOL', '1e-2')}: threads {ma:.3f} s, mpi {mb:.3f} s, mpi/threads {mb / ma:.2f}")
PY
done
