#!/usr/bin/env bash
# The defaults' benchmark (docs/DEFAULTS.md): `asapp solve GRAPH --robots 5` with nothing else set.
#   threads  interleaved with `asapp_speed_bench --runs 1 --step 0.5` (the tuned reference), RUNS
#            times, on CSAIL and sphere2500: time to global gradnorm 1e-2 from trace.csv;
#   sim      `--transport sim --comm-period 0.1 --time-limit 60` (the paper's Table I delay):
#            final gap of the rounded estimate on CSAIL, Intel (1228), parking-garage, sphere2500;
#   all      every graph of the directory on threads, 60 s limit: time to 1e-2, final gap.
# f* comes from `asapp certify`. Prints one line per run and the medians.
# usage: scripts/bench-defaults.sh DATASETS_DIR [threads|sim|all ...]   (env: ASAPP_BUILD_DIR, RUNS=5)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
datasets=${1:?usage: scripts/bench-defaults.sh DATASETS_DIR [threads|sim|all ...]}
shift
parts=("$@")
[ ${#parts[@]} -eq 0 ] && parts=(threads sim)
build="${ASAPP_BUILD_DIR:-$root/build}"
asapp="$build/apps/asapp"
bench="$build/apps/asapp_speed_bench"
runs=${RUNS:-5}
export OMP_NUM_THREADS=1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

fstar() { "$asapp" certify "$1" --json --quiet 2>/dev/null | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["f_star"])'; }
# time of the first trace sample with gradnorm <= 1e-2 ("inf" if none), then the final gap
reading() {
  /usr/bin/python3 - "$1" <<'PY'
import csv, json, os, sys
d = sys.argv[1]
t = "inf"
for row in csv.DictReader(open(os.path.join(d, "trace.csv"))):
    if float(row["gradnorm"]) <= 1e-2:
        t = f"{float(row['time_s']):.3f}"
        break
s = json.load(open(os.path.join(d, "summary.json")))
gap = s.get("optimality_gap")
print(t, "-" if gap is None else f"{gap:.3g}", s["termination"])
PY
}
median() { /usr/bin/python3 -c 'import statistics,sys; v=[float(x) for x in sys.argv[1:]]; print(f"{statistics.median(v):.3f}")' "$@"; }

for part in "${parts[@]}"; do
  case "$part" in
    threads)
      for g in CSAIL sphere2500; do
        ref=() def=()
        for k in $(seq "$runs"); do
          b=$("$bench" --datasets "$datasets" --runs 1 --step 0.5 --graph "$datasets/$g.g2o" 2>&1 | awk -v g="$g.g2o" '$1==g {print $3}')
          "$asapp" solve "$datasets/$g.g2o" --robots 5 --out "$out/$g" --quiet >/dev/null 2>&1 || true
          read -r t _ _ < <(reading "$out/$g")
          echo "threads $g run $k: speed_bench --step 0.5 $b s, defaults $t s"
          ref+=("$b") def+=("$t")
        done
        echo "threads $g median: speed_bench $(median "${ref[@]}") s, defaults $(median "${def[@]}") s"
      done ;;
    sim)
      for g in CSAIL input_INTEL_g2o parking-garage sphere2500; do
        f=$(fstar "$datasets/$g.g2o")
        "$asapp" solve "$datasets/$g.g2o" --robots 5 --transport sim --comm-period 0.1 --time-limit 60 --f-star "$f" \
          --out "$out/sim-$g" --quiet >/dev/null 2>&1 || true
        read -r t gap term < <(reading "$out/sim-$g")
        echo "sim $g: final gap $gap ($term), gradnorm 1e-2 at $t virtual s"
      done ;;
    all)
      for path in "$datasets"/*.g2o; do
        g=$(basename "$path" .g2o)
        f=$(fstar "$path")
        "$asapp" solve "$path" --robots 5 --f-star "$f" --out "$out/all-$g" --quiet >/dev/null 2>&1 || true
        read -r t gap term < <(reading "$out/all-$g")
        echo "all $g: gradnorm 1e-2 at $t s, final gap $gap ($term)"
      done ;;
    *) echo "unknown part '$part' (threads, sim, all)" >&2; exit 2 ;;
  esac
done
