#!/usr/bin/env bash
# The Phi_SLP study's tables and figures from its committed per-case summaries
# (docs/REPRODUCTION.md, "The Phi_SLP study"): the three presets (mu = 1000, 0, 10000) collected
# with `sedpack sweep --collect --summaries`, the eta-convergence figure (Phi against eta, one
# curve per alpha), and the Markdown table (scripts/slp_table.py) in DEST/table.md. Writes, into
# DEST (default docs/figures/slp), mu1000/, mu0/ and mu10000/ with each preset's results.csv,
# results_mean.csv and PNG figures (none for a preset with no finished case yet). Everything is
# made in a temporary folder first; DEST's folders and table are replaced only when all of it
# succeeded. With the default DEST the table is also copied into docs/REPRODUCTION.md, between
# its lines `<!-- slp table: ... -->` and `<!-- end of slp table -->`.
#   bash scripts/slp_tables.sh [DEST]          (needs build/bin/sedpack; Debian's /usr/bin/python3)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="${1:-$root/docs/figures/slp}"
sedpack="$root/build/bin/sedpack"
[ -x "$sedpack" ] || { echo "slp_tables.sh: no $sedpack (bash scripts/build.sh)" >&2; exit 2; }
mkdir -p "$dest"
tmp="$(mktemp -d "$dest/.slp_tables.XXXXXX")"  # in DEST: the final moves are renames
trap 'rm -rf "$tmp"' EXIT
kept=(--summaries "$root/docs/figures/slp/cases" --summaries "$root/docs/figures/slp_bed_54/cases")
names=(mu1000 mu0 mu10000)
tables=()
for preset in slp:mu1000 slp_mu0:mu0 slp_mu10000:mu10000; do
  file="${preset%%:*}" name="${preset##*:}"
  rc=0
  "$sedpack" sweep "$root/examples/sweeps/$file.toml" --collect --out "$tmp/run/$name" \
    "${kept[@]}" || rc=$?
  # 4: some cases have no summary yet (a study in progress); anything else is an error.
  [ "$rc" = 0 ] || [ "$rc" = 4 ] || exit "$rc"
  mkdir -p "$tmp/new/$name"
  cp "$tmp/run/$name/results.csv" "$tmp/run/$name/results_mean.csv" "$tmp/new/$name/"
  if [ "$(wc -l < "$tmp/run/$name/results.csv")" -gt 1 ]; then
    tables+=("$tmp/new/$name/results_mean.csv:mu=${name#mu}")
    if [ "$name" = mu1000 ]; then
      /usr/bin/python3 "$root/scripts/plot_sweep.py" "$tmp/run/$name" --y packing_fraction \
        --x fluid.viscosity --curves particles.aspect_ratio --logx "${kept[@]}" > /dev/null
    fi
    for png in "$tmp/run/$name/"*.png; do
      if [ -e "$png" ]; then cp "$png" "$tmp/new/$name/"; fi
    done
  fi
done
if [ "${#tables[@]}" -gt 0 ]; then
  /usr/bin/python3 "$root/scripts/slp_table.py" "${tables[@]}" > "$tmp/new/table.md"
fi
for name in "${names[@]}"; do
  rm -rf "${dest:?}/$name"
  mv "$tmp/new/$name" "$dest/$name"
done
if [ -e "$tmp/new/table.md" ]; then
  mv "$tmp/new/table.md" "$dest/table.md"
  echo "slp_tables.sh: $dest/table.md"
  # The copy of the table in docs/REPRODUCTION.md, between its two marker lines (default DEST).
  doc="$root/docs/REPRODUCTION.md"
  if [ "$dest" = "$root/docs/figures/slp" ] && grep -q '^<!-- slp table:' "$doc"; then
    /usr/bin/python3 - "$doc" "$dest/table.md" "$tmp/doc.md" <<'PY'
import sys
doc, table, out = sys.argv[1:]
lines = open(doc).read().split("\n")
a = next(i for i, l in enumerate(lines) if l.startswith("<!-- slp table:"))
b = next(i for i, l in enumerate(lines) if l.startswith("<!-- end of slp table"))
new = lines[: a + 1] + open(table).read().rstrip("\n").split("\n") + lines[b:]
open(out, "w").write("\n".join(new))
PY
    mv "$tmp/doc.md" "$doc"
    echo "slp_tables.sh: its table in $doc"
  fi
fi
