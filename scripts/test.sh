#!/usr/bin/env bash
# The README's test command: installs dependencies, builds, runs the default test suite
# (labels unit, physics, regression; the `long` label is left out: run it with `ctest -L long`).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/build.sh"
cd "$root/build"
ctest --output-on-failure -LE long -j "$(nproc)" "$@"
