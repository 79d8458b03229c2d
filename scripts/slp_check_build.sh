#!/usr/bin/env bash
# Whether a build may continue the Phi_SLP study (docs/REPRODUCTION.md, "The cut study"): runs
# the study's cheapest case (slp_cut.toml's first case: alpha = 1, eta = 0.05 Pa s, seed 1; about
# 70 s of one core) with that build and compares its summary.json with the committed one
# (scripts/compare_summaries.py: every value but the wall times and the build). Exit status 0
# when they are the same bit for bit (the build's exact path is the study's), 1 when not.
#   bash scripts/slp_check_build.sh [SEDPACK_BINARY]      (default build/bin/sedpack)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
sedpack="${1:-$root/build/bin/sedpack}"
[ -x "$sedpack" ] || { echo "slp_check_build.sh: no $sedpack (bash scripts/build.sh)" >&2; exit 2; }
case_dir="run.seed=1__particles.aspect_ratio=1__fluid.viscosity=0.05"
reference="$root/docs/figures/slp/cases/$case_dir/summary.json"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# Shard 0 of 40 of the 40-case preset is its case 0: the case exactly as the study runs it.
"$sedpack" --version
"$sedpack" sweep "$root/examples/sweeps/slp_cut.toml" --shard 0/40 --jobs 1 --out "$tmp" --quiet
/usr/bin/python3 "$root/scripts/compare_summaries.py" "$reference" "$tmp/$case_dir/summary.json"
