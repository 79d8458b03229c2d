#!/usr/bin/env bash
# Configures and builds sedpack (Release) into ./build. Used by demo.sh and test.sh.
# Extra arguments go to the build step, e.g. `bash scripts/build.sh --target sedpack`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="${SEDPACK_BUILD_JOBS:-$(nproc)}"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$root/build" -j "$jobs" "$@"
