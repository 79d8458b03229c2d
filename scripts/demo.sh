#!/usr/bin/env bash
# The README's main command: installs dependencies, builds, runs the demo.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/build.sh"
out="${1:-$root/demo-out}"
mkdir -p "$out"
"$root/build/bench/bench_contact" --benchmark_min_time=0.2 --benchmark_out="$out/bench_contact.json" \
  --benchmark_out_format=json
echo "demo: contact-geometry benchmark written to $out/bench_contact.json"
