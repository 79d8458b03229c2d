#!/usr/bin/env bash
# The README's main command: installs dependencies, builds, runs the demo sedimentation
# (examples/demo.toml: 300 grains, alpha = 0.6, mu = 1000, eta = 0.1 Pa s), analyses the packing
# and draws it. Usage: bash scripts/demo.sh [OUT_DIR]   (default: ./demo-out)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/build.sh" --target sedpack
out="${1:-$root/demo-out}"
rm -rf "$out"
"$root/build/bin/sedpack" run "$root/examples/demo.toml" --out "$out"
"$root/build/bin/sedpack" render "$out"
echo
echo "demo: outputs in $out"
echo "  summary.json    packing fraction, contact number, orientational order (and the config)"
echo "  packing_*.png   pictures of the packing; profile.png, orientation.png: plots"
echo "  frames.pvd      ParaView time series (docs/VISUALIZE.md); packing.xyz for OVITO"
