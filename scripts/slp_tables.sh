#!/usr/bin/env bash
# The Phi_SLP study's tables and figures from its committed per-case summaries
# (docs/REPRODUCTION.md, "The Phi_SLP study"): the three presets (mu = 1000, 0, 10000) collected
# with `sedpack sweep --collect --summaries`, the eta-convergence figure (Phi against eta, one
# curve per alpha), and the Markdown table (scripts/slp_table.py) in DEST/table.md. Writes, into
# DEST (default docs/figures/slp), mu1000/, mu0/ and mu10000/ with each preset's results.csv,
# results_mean.csv and PNG figures (none for a preset with no finished case yet).
#   bash scripts/slp_tables.sh [DEST]          (needs build/bin/sedpack; Debian's /usr/bin/python3)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="${1:-$root/docs/figures/slp}"
sedpack="$root/build/bin/sedpack"
[ -x "$sedpack" ] || { echo "slp_tables.sh: no $sedpack (bash scripts/build.sh)" >&2; exit 2; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
kept=(--summaries "$root/docs/figures/slp/cases" --summaries "$root/docs/figures/slp_bed_54/cases")
tables=()
for preset in slp:mu1000 slp_mu0:mu0 slp_mu10000:mu10000; do
  file="${preset%%:*}" name="${preset##*:}"
  rc=0
  "$sedpack" sweep "$root/examples/sweeps/$file.toml" --collect --out "$tmp/$name" "${kept[@]}" \
    || rc=$?
  # 4: some cases have no summary yet (a study in progress); anything else is an error.
  [ "$rc" = 0 ] || [ "$rc" = 4 ] || exit "$rc"
  mkdir -p "$dest/$name"
  cp "$tmp/$name/results.csv" "$tmp/$name/results_mean.csv" "$dest/$name/"
  if [ "$(wc -l < "$tmp/$name/results.csv")" -gt 1 ]; then
    mu="${name#mu}"
    tables+=("$dest/$name/results_mean.csv:mu=$mu")
    if [ "$name" = mu1000 ]; then
      /usr/bin/python3 "$root/scripts/plot_sweep.py" "$tmp/$name" --y packing_fraction \
        --x fluid.viscosity --curves particles.aspect_ratio "${kept[@]}" > /dev/null
    fi
    cp "$tmp/$name/"*.png "$dest/$name/" 2> /dev/null || true
  fi
done
if [ "${#tables[@]}" -gt 0 ]; then
  /usr/bin/python3 "$root/scripts/slp_table.py" "${tables[@]}" > "$tmp/table.md"
  mv "$tmp/table.md" "$dest/table.md"
  echo "slp_tables.sh: $dest/table.md"
fi
