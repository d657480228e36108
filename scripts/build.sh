#!/usr/bin/env bash
# Configures and builds asapp (Release, Ninja) into ${ASAPP_BUILD_DIR:-build}, installing missing
# Debian packages first. Extra arguments go to the cmake configure step. ASAPP_BUILD_TARGET names
# one target to build (run-demo builds only the CLI, `asapp_cli`); unset, everything is built.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/install-deps.sh"
build="${ASAPP_BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" --parallel "${ASAPP_BUILD_JOBS:-2}" ${ASAPP_BUILD_TARGET:+--target "$ASAPP_BUILD_TARGET"}
