#!/usr/bin/env bash
# The Phi_SLP study's tables and figures from its committed per-case summaries
# (docs/REPRODUCTION.md, "The Phi_SLP study"): the three presets (mu = 1000, 0, 10000) collected
# with `sedpack sweep --collect --summaries`, the eta-convergence figure (Phi against eta, one
# curve per alpha), Phi, Z and chi against the Stokes number (scripts/plot_stokes_number.py; mu = 1000),
# and the Markdown table (scripts/slp_table.py) in DEST/table.md. Writes, into
# DEST (default docs/figures/slp), mu1000/, mu0/ and mu10000/ with each preset's results.csv,
# results_mean.csv and PNG figures (none for a preset with no finished case yet). Everything is
# made in a temporary folder first; DEST's folders and table are replaced only when all of it
# succeeded. With the default DEST the table is also copied into docs/REPRODUCTION.md, between
# its lines `<!-- slp table: ... -->` and `<!-- end of slp table -->`.
#
# With --check nothing is written: the tables are made in a temporary folder and compared with
# the committed ones (docs/figures/slp/table.md, each preset's results.csv and results_mean.csv,
# and the table in docs/REPRODUCTION.md; the PNG figures are not compared, their bytes depend on
# matplotlib's version). Exit 1 names every file that differs: summaries were committed or
# changed without remaking the tables, or a table was edited by hand.
#   bash scripts/slp_tables.sh [DEST]          (needs build/bin/sedpack; Debian's /usr/bin/python3)
#   bash scripts/slp_tables.sh --check
# SEDPACK=PATH names another sedpack binary (the collect step only reads the summaries).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
check=0
if [ "${1:-}" = "--check" ]; then
  check=1
  shift
fi
dest="${1:-$root/docs/figures/slp}"
sedpack="${SEDPACK:-$root/build/bin/sedpack}"
[ -x "$sedpack" ] || { echo "slp_tables.sh: no $sedpack (bash scripts/build.sh)" >&2; exit 2; }
if [ "$check" = 1 ]; then
  tmp="$(mktemp -d)"
else
  mkdir -p "$dest"
  tmp="$(mktemp -d "$dest/.slp_tables.XXXXXX")"  # in DEST: the final moves are renames
fi
trap 'rm -rf "$tmp"' EXIT
kept=(--summaries "$root/docs/figures/slp/cases" --summaries "$root/docs/figures/slp_bed_54/cases")
names=(mu1000 mu0 mu10000)
tables=()
for preset in slp:mu1000 slp_mu0:mu0 slp_mu10000:mu10000; do
  file="${preset%%:*}" name="${preset##*:}"
  rc=0
  if [ "$check" = 1 ]; then
    "$sedpack" sweep "$root/examples/sweeps/$file.toml" --collect --out "$tmp/run/$name" \
      "${kept[@]}" > "$tmp/collect_$name.log" 2>&1 || rc=$?
  else
    "$sedpack" sweep "$root/examples/sweeps/$file.toml" --collect --out "$tmp/run/$name" \
      "${kept[@]}" || rc=$?
  fi
  # 4: some cases have no summary yet (a study in progress); anything else is an error.
  if [ "$rc" != 0 ] && [ "$rc" != 4 ]; then
    [ "$check" = 0 ] || cat "$tmp/collect_$name.log" >&2
    exit "$rc"
  fi
  mkdir -p "$tmp/new/$name"
  cp "$tmp/run/$name/results.csv" "$tmp/run/$name/results_mean.csv" "$tmp/new/$name/"
  if [ "$(wc -l < "$tmp/run/$name/results.csv")" -gt 1 ]; then
    tables+=("$tmp/new/$name/results_mean.csv:mu=${name#mu}")
    if [ "$name" = mu1000 ] && [ "$check" = 0 ]; then
      /usr/bin/python3 "$root/scripts/plot_sweep.py" "$tmp/run/$name" --y packing_fraction \
        --x fluid.viscosity --curves particles.aspect_ratio --logx "${kept[@]}" > /dev/null
      # Phi, Z and chi against the Stokes number of the settling, per alpha, from the same cases.
      /usr/bin/python3 "$root/scripts/plot_stokes_number.py" "$tmp/run/$name/phi_vs_stokes.png" \
        --bed "5.4 cm" "$root/docs/figures/slp/cases" "$root/docs/figures/slp_bed_54/cases" > /dev/null
    fi
    for png in "$tmp/run/$name/"*.png; do
      if [ -e "$png" ]; then cp "$png" "$tmp/new/$name/"; fi
    done
  fi
done
if [ "${#tables[@]}" -gt 0 ]; then
  /usr/bin/python3 "$root/scripts/slp_table.py" "${tables[@]}" > "$tmp/new/table.md"
fi
if [ "$check" = 1 ]; then
  # Compare with the committed tables; the table in docs/REPRODUCTION.md is the block between
  # its marker lines.
  stale=()
  for name in "${names[@]}"; do
    for f in results.csv results_mean.csv; do
      cmp -s "$tmp/new/$name/$f" "$dest/$name/$f" || stale+=("$dest/$name/$f")
    done
  done
  if [ -e "$tmp/new/table.md" ]; then
    cmp -s "$tmp/new/table.md" "$dest/table.md" || stale+=("$dest/table.md")
    doc="$root/docs/REPRODUCTION.md"
    sed -n '/^<!-- slp table:/,/^<!-- end of slp table/p' "$doc" | sed '1d;$d' > "$tmp/doc_table.md"
    cmp -s "$tmp/new/table.md" "$tmp/doc_table.md" || stale+=("$doc (its slp table)")
  fi
  if [ "${#stale[@]}" -gt 0 ]; then
    for f in "${stale[@]}"; do
      echo "slp_tables.sh: $f is not what the committed summaries give (bash scripts/slp_tables.sh remakes it)" >&2
    done
    exit 1
  fi
  echo "slp_tables.sh: the committed tables are those of the committed summaries"
  exit 0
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
