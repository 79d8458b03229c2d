#!/usr/bin/env bash
# Writes the checkpoint seeds of fuzz/corpus/fuzz_checkpoint/ with the sedpack binary given
# (default build/bin/sedpack), in that binary's checkpoint format: four checkpoints of tiny runs
# (a floor with contacts, a random base layer, the Stokes fluid, triaxial grains) and the damaged
# copies of the first (one byte appended, cut in half, one byte flipped). Rerun it whenever the
# checkpoint format tag (src/sedpack/engine/checkpoint.hpp) changes. bad_old_format.bin, bad_empty.bin
# and bad_trailer_only.bin are kept as they are.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$root/build/bin/sedpack}
dest=$root/fuzz/corpus/fuzz_checkpoint
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# name, then the config body
seed() {
  local name=$1
  printf '%s\n' "$2" > "$tmp/$name.toml"
  "$bin" run "$tmp/$name.toml" --out "$tmp/$name" --quiet
  cp "$tmp/$name/checkpoint.bin" "$dest/$name.bin"
}
# particles, then extra fluid keys
grains() {
  printf '[particles]\ncount = 10\nequivalent_radius = 0.002\n%s\n[fluid]\nviscosity = 0.1\n%s\n' \
    "$1" "$2"
  printf '[output]\nframe_interval = 0.0\n'
}
prolate='aspect_ratio = 0.6'
seed floor_contacts "[domain]
width = 0.015
height = 0.006
base = \"floor\"
$(grains "$prolate" "")
[run]
max_steps = 20000
threads = 1
[analysis]
slab_thickness = 0.002"
seed random_layer "[domain]
width = 0.015
height = 0.02
$(grains "$prolate" "")
[run]
max_steps = 200
threads = 1"
seed stokes "[domain]
width = 0.03
height = 0.09
$(grains "$prolate" 'model = "stokes"
cell_size = 0.01')
[run]
max_steps = 50
threads = 1"
seed triaxial "[domain]
width = 0.015
height = 0.02
$(grains 'shape = "ellipsoid"
axis_ratios = [0.8, 1.0, 1.25]' "")
[run]
max_steps = 200
threads = 1"

src=$dest/floor_contacts.bin
size=$(stat -c %s "$src")
{ cat "$src"; printf '\0'; } > "$dest/bad_appended.bin"
head -c $((size / 2)) "$src" > "$dest/bad_truncated.bin"
cp "$src" "$dest/bad_flipped.bin"
# flip one byte of the embedded config (byte 29): the CRC no longer matches
orig=$(od -An -tu1 -j28 -N1 "$src" | tr -d ' ')
printf "$(printf '\\%03o' $((orig ^ 0x05)))" | dd of="$dest/bad_flipped.bin" bs=1 seek=28 conv=notrunc status=none
ls -l "$dest"
