#!/usr/bin/env bash
# MPI across "hosts": three network namespaces bridged by veth pairs (docs/DESIGN.md "MPI across hosts"),
# one rank in each, every byte over TCP (btl tcp, osc ucx with UCX_TLS=tcp). Checks that
#  1. a read of a rank that computes for 2 s without MPI calls completes in milliseconds (the
#     progress thread), and reports how long it takes without the thread;
#  2. a 3-rank solve converges to the sim executor's optimum.
# Needs root and `ip netns`; skips (exit 77) when namespaces cannot be made, unless
# ASAPP_REQUIRE_MPI=1. Namespaces get unique names and are always removed.
# usage: cross_host_test.sh ASAPP_CLI BUSY_OWNER_TEST DATA_DIR
set -u
asapp=$1 busy=$2 data=$3
skip() {
  if [ "${ASAPP_REQUIRE_MPI:-0}" = 1 ]; then echo "FAIL (ASAPP_REQUIRE_MPI=1): $*"; exit 1; fi
  echo "SKIP: $*"; exit 77
}
fail() { echo "FAIL: $*"; exit 1; }
[ "$(id -u)" = 0 ] || skip "needs root for network namespaces"
command -v ip >/dev/null && command -v unshare >/dev/null || skip "needs ip (iproute2) and unshare"
mpirun=${ASAPP_MPIEXEC:-mpirun}
"$mpirun" --version 2>/dev/null | grep -qiE "open ?mpi|openrte" || skip "the namespace launch recipe is for Open MPI's mpirun"

tag="am$$"
br="${tag}br"
ns=("${tag}h1" "${tag}h2" "${tag}h3")
work=$(mktemp -d)
cleanup() {
  for n in "${ns[@]}" "$br"; do
    for p in $(ip netns pids "$n" 2>/dev/null); do kill -9 "$p" 2>/dev/null; done
    ip netns del "$n" 2>/dev/null
    rm -rf "/etc/netns/$n"
  done
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

ip netns add "$br" 2>/dev/null || skip "cannot create network namespaces here"
ip -n "$br" link add br0 type bridge || skip "cannot create a bridge"
ip -n "$br" link set br0 up
for k in 1 2 3; do
  n=${ns[k-1]}
  ip netns add "$n" || fail "ip netns add $n"
  ip -n "$br" link add "v$k" type veth peer name eth0 netns "$n" || fail "veth for $n"
  ip -n "$br" link set "v$k" master br0 up
  ip -n "$n" link set lo up
  ip -n "$n" addr add "10.213.7.$k/24" dev eth0
  ip -n "$n" link set eth0 up
  mkdir -p "/etc/netns/$n"
  printf '127.0.0.1 localhost\n10.213.7.1 h1\n10.213.7.2 h2\n10.213.7.3 h3\n' >"/etc/netns/$n/hosts"
done
printf 'h1 slots=1\nh2 slots=1\nh3 slots=1\n' >"$work/hosts"
# mpirun's "ssh": run the daemon in the host's namespace with the host's own hostname.
cat >"$work/rsh" <<AGENT
#!/bin/sh
while [ "\${1#-}" != "\$1" ]; do shift; done
host=\$1; shift
case \$host in h1) n=${ns[0]};; h2) n=${ns[1]};; h3) n=${ns[2]};; *) echo "unknown host \$host" >&2; exit 1;; esac
exec ip netns exec \$n unshare --uts /bin/sh -c "hostname \$host; \$*"
AGENT
chmod +x "$work/rsh"

unset OMPI_MCA_osc  # the one-host tests' setting; here every byte goes over TCP
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
# run NP PROGRAM ARGS...: mpirun inside h1, bounded by a timeout.
run() {
  local np=$1; shift
  timeout 150 ip netns exec "${ns[0]}" unshare --uts /bin/sh -c 'hostname h1; exec "$@"' sh \
    "$mpirun" --hostfile "$work/hosts" -np "$np" --mca plm_rsh_agent "$work/rsh" --mca plm_rsh_no_tree_spawn 1 \
    --mca oob_tcp_if_include eth0 --mca btl_tcp_if_include eth0 --mca btl tcp,self --mca pml ob1 \
    --mca osc ucx -x UCX_TLS=tcp,self -x UCX_NET_DEVICES=eth0 -x OMP_NUM_THREADS -x ASAPP_MPI_PROGRESS_PERIOD \
    "$@"
}

status=0
echo "== busy owner across hosts, progress thread every 1 ms"
export ASAPP_MPI_PROGRESS_PERIOD=0.001
out=$(run 2 "$busy" 2>&1); rc=$?
echo "$out" | grep -E "busy owner|FAIL|OK \]"
[ $rc = 0 ] || { echo "$out" | tail -20; echo "FAIL: busy-owner read across hosts (exit $rc)"; status=1; }

echo "== busy owner across hosts, no progress thread (for comparison; not a failure)"
export ASAPP_MPI_PROGRESS_PERIOD=0
run 2 "$busy" 2>&1 | grep -E "busy owner"
export ASAPP_MPI_PROGRESS_PERIOD=0.001

echo "== 3-rank solve across hosts"
graph="$data/sim3_small/graph.g2o"
"$asapp" solve "$graph" --robots 3 --transport sim --grad-tol 1e-4 --out "$work/sim" --quiet || fail "sim reference"
# --rate 1000: the three "hosts" share this machine's two cores; at the default rate 0 each rank
# computes without pause and starves the progress threads that serve its neighbours' reads (CI
# under load: gradnorm 0.03 after 66 s; alone it converges either way).
out=$(run 3 "$asapp" solve "$graph" --transport mpi --robots 3 --rate 1000 --grad-tol 1e-3 --time-limit 90 --out "$work/mpi" 2>&1); rc=$?
echo "$out" | grep -E "^mpi:|termination|cost:|seconds_optimize"
if [ $rc != 0 ]; then echo "$out" | tail -20; echo "FAIL: solve across hosts (exit $rc)"; status=1; fi
if [ -f "$work/mpi/summary.json" ]; then
  /usr/bin/env python3 - "$work/sim/summary.json" "$work/mpi/summary.json" <<'PY' || status=1
import json, sys
sim, mpi = (json.load(open(p)) for p in sys.argv[1:3])
# The same optimum: cost agreement and a small global gradient. Over TCP on a loaded 2-core
# machine the distributed stop test (every robot below --grad-tol for 3 checks) may not pass
# before the time limit, so "time_limit" is accepted when the iterate is there.
ok = (mpi["termination"] in ("converged", "time_limit") and abs(mpi["cost"] - sim["cost"]) <= 1e-6 * sim["cost"]
      and mpi["gradnorm"] < 1e-2)
print(f"sim cost {sim['cost']:.10g}, mpi cost {mpi['cost']:.10g}, mpi gradnorm {mpi['gradnorm']:.3g}, "
      f"termination {mpi['termination']}")
sys.exit(0 if ok else 1)
PY
else
  echo "FAIL: no summary.json"; status=1
fi
[ $status = 0 ] && echo "PASS"
exit $status
