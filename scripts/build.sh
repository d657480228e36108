#!/usr/bin/env bash
# Configures and builds asapp (Release, Ninja) into ${ASAPP_BUILD_DIR:-build}, installing missing
# Debian packages first. Extra arguments go to the cmake configure step.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/install-deps.sh"
build="${ASAPP_BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" --parallel "${ASAPP_BUILD_JOBS:-2}"
