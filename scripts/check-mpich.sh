#!/usr/bin/env bash
# Builds asapp against Debian's MPICH (instead of the default Open MPI) in a second build
# directory and runs the one-host MPI tests (ctest label mpi), so that nothing depends on one MPI
# implementation. Needs the packages mpich and libmpich-dev (scripts/install-deps.sh).
# usage: scripts/check-mpich.sh [BUILD_DIR]   (default build-mpich; env JOBS, default 2)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-mpich}
for tool in mpicxx.mpich mpiexec.mpich; do
  command -v "$tool" >/dev/null || { echo "check-mpich: $tool not found (apt-get install mpich libmpich-dev)" >&2; exit 1; }
done
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DASAPP_WITH_LCM=OFF \
  -DMPI_CXX_COMPILER="$(command -v mpicxx.mpich)" -DMPI_C_COMPILER="$(command -v mpicc.mpich)" \
  -DMPIEXEC_EXECUTABLE="$(command -v mpiexec.mpich)"
grep -q "mpich" "$build/CMakeCache.txt" || { echo "check-mpich: the configuration did not pick MPICH" >&2; exit 1; }
cmake --build "$build" -j "${JOBS:-2}" --target asapp_cli mpi_seqlock_window_test mpi_busy_owner_test mpi_solve_test
# MPICH never progresses a passive target by itself, even on one host: the progress thread
# (default 1 ms) is what keeps reads of a busy rank short here.
OMP_NUM_THREADS=1 ctest --test-dir "$build" -L mpi -E mpi_cross_host_test --output-on-failure
