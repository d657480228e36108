#!/usr/bin/env bash
# LCM benchmark (issue 6): a team of N processes over udpm inside a private network namespace
# against the threads executor on the same graph, REPEAT times each, interleaved.
# Reports per run: time to the global gradnorm TOL (LCM: from robot 0's trace of shared snapshots,
# --trace-snapshots; threads: its trace.csv), one-way latency of separator messages (median, p99)
# and bytes per second sent per robot. Needs root (ip netns). Uses /usr/bin/python3 for the figures.
# ASAPP_BENCH_TIME_LIMIT (default 60 s) bounds each run; ASAPP_BENCH_KEEP=1 keeps the run directory.
#
#   scripts/bench-lcm.sh [GRAPH] [N] [REPEAT] [TOL] -- extra solve flags
#   e.g. scripts/bench-lcm.sh "$ASAPP_DATASETS/CSAIL.g2o" 5 3 1e-2
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
graph="${1:-${ASAPP_DATASETS:-$root/../shared/datasets}/CSAIL.g2o}"
robots="${2:-5}"
repeat="${3:-3}"
tol="${4:-1e-2}"
shift $(( $# < 4 ? $# : 4 ))
[ "${1:-}" = "--" ] && shift
asapp="${ASAPP_BUILD_DIR:-$root/build}/apps/asapp"
export OMP_NUM_THREADS=1
work="$(mktemp -d /tmp/asapp-bench-lcm.XXXXXX)"
ns="asapp-bench-$$"
cleanup() { ip netns del "$ns" 2>/dev/null || true; rm -rf "$work"; }
[ -n "${ASAPP_BENCH_KEEP:-}" ] && trap "ip netns del $ns 2>/dev/null; echo kept $work" EXIT || trap cleanup EXIT
ip netns add "$ns"
ip -n "$ns" link set lo up
ip -n "$ns" route add 224.0.0.0/4 dev lo
common=(--robots "$robots" --time-limit "${ASAPP_BENCH_TIME_LIMIT:-60}" --grad-tol 1e-4 --trace-period 0.05 "$@")

for rep in $(seq 1 "$repeat"); do
  out="$work/lcm$rep"
  pids=()
  for k in $(seq $((robots - 1)) -1 0); do
    extra=()
    [ "$k" = 0 ] && extra=(--gather --trace-snapshots)
    ip netns exec "$ns" "$asapp" solve "$graph" --transport lcm --robot "$k" --team "bench$$x$rep" \
      --out "$out" "${common[@]}" "${extra[@]}" >"$work/lcm$rep.$k.log" 2>&1 &
    pids+=($!)
  done
  for p in "${pids[@]}"; do wait "$p" || echo "lcm run $rep: a robot failed (see logs)" >&2; done
  "$asapp" solve "$graph" --transport threads --out "$work/threads$rep" "${common[@]}" >"$work/threads$rep.log" 2>&1 ||
    echo "threads run $rep failed" >&2
done

/usr/bin/python3 - "$work" "$repeat" "$robots" "$tol" <<'EOF'
import csv, json, statistics, sys
work, repeat, robots, tol = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
def time_to(path):
    try:
        for row in csv.DictReader(open(path)):
            if row["gradnorm"] and float(row["gradnorm"]) < tol:
                return float(row["time_s"])
    except FileNotFoundError:
        pass
    return float("nan")
rows = []
for rep in range(1, repeat + 1):
    lcm_t = time_to(f"{work}/lcm{rep}/trace.csv")
    thr_t = time_to(f"{work}/threads{rep}/trace.csv")
    lat, lat99, bps = [], [], []
    for k in range(robots):
        try:
            j = json.load(open(f"{work}/lcm{rep}/robot_{k}.summary.json"))
        except FileNotFoundError:
            continue
        lat.append(j["lcm"]["latency_median_s"]); lat99.append(j["lcm"]["latency_p99_s"])
        secs = j["seconds"]["optimize"] or float("nan")
        bps.append(j["lcm"]["bytes_sent"] / secs)
    rows.append((lcm_t, thr_t, statistics.median(lat) if lat else float("nan"),
                 max(lat99) if lat99 else float("nan"), statistics.median(bps) if bps else float("nan")))
    print(f"run {rep}: time to gradnorm<{tol:g}: lcm {lcm_t:.3f} s, threads {thr_t:.3f} s; "
          f"latency median {rows[-1][2]*1e6:.0f} us, p99 {rows[-1][3]*1e6:.0f} us; "
          f"sent {rows[-1][4]/1e6:.2f} MB/s per robot (median)")
# A run that never reached TOL counts as slower than any that did (inf), so the median stays defined.
inf_if_nan = lambda v: float("inf") if v != v else v
med = lambda i: statistics.median([inf_if_nan(r[i]) if i < 2 else r[i] for r in rows])
print(f"median of {repeat}: lcm {med(0):.3f} s, threads {med(1):.3f} s, ratio {med(0)/med(1):.2f} "
      f"(inf: not reached within the time limit); "
      f"latency {med(2)*1e6:.0f} us (p99 {med(3)*1e6:.0f} us); {med(4)/1e6:.2f} MB/s per robot")
EOF
