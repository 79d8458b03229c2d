#!/usr/bin/env bash
# Builds and runs the engine benchmarks (bench/bench_engine.cpp; docs/PERFORMANCE.md, "Engine")
# and writes one CSV per group into BUILD/bench/:
#   engine_bed.csv       case (a): settled 1000-grain bed, and its random fill falling, 1 and 2 threads
#   engine_scaling.csv   the bed tiled to 1e3, 1e4 and 1e5 grains, 1 and 2 threads (fewer steps)
#   engine_pairs.csv     the pair loop's mid phase and PW narrow phase, separately
# The settled bed is made on the first run (a few minutes) and cached in BUILD/bench/cache/.
#
# Usage: bash scripts/bench.sh [REPETITIONS]      (default 5; medians are in the CSV rows
#        ending in _median)
# Environment: BUILD_DIR (default ./build), SEDPACK_BUILD_JOBS (default nproc),
#        BENCH_DEMO=1 also times the demo end to end (examples/demo.toml, `sedpack run`),
#        BENCH_BED_FILE=particles.csv BENCH_BED_CONFIG=config.toml also times that settled
#        packing (BedFile; e.g. a finished quick-sweep case at alpha = 0.3) -> engine_bedfile.csv,
#        OMP_WAIT_POLICY (default passive here).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
reps="${1:-5}"
jobs="${SEDPACK_BUILD_JOBS:-$(nproc)}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSEDPACK_BUILD_BENCH=ON >/dev/null
cmake --build "$build" -j "$jobs" --target bench_engine
# Threads sleep instead of spinning at barriers unless told otherwise: on a shared (oversubscribed)
# machine a spinning OpenMP team is descheduled at every barrier and two threads run 10x slower
# than one (docs/PERFORMANCE.md, "Two threads").
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
bin="$build/bench/bench_engine"
out="$build/bench"
common=(--benchmark_repetitions="$reps" --benchmark_out_format=csv)

echo "== case (a): settled bed, and the falling fill, 1 and 2 threads"
"$bin" "${common[@]}" --benchmark_filter='^(Bed|Fall)/' --benchmark_out="$out/engine_bed.csv"
echo "== scaling: 1e3, 1e4 and 1e5 grains"
"$bin" "${common[@]}" --benchmark_filter='^Scaling/' --benchmark_out="$out/engine_scaling.csv"
echo "== pair-loop phases"
"$bin" "${common[@]}" --benchmark_filter='^BedPairs/' --benchmark_out="$out/engine_pairs.csv"

if [[ -n "${BENCH_BED_FILE:-}" && -n "${BENCH_BED_CONFIG:-}" ]]; then
  echo "== settled bed from $BENCH_BED_FILE"
  "$bin" "${common[@]}" --bed_file="$BENCH_BED_FILE" --bed_config="$BENCH_BED_CONFIG" \
    --benchmark_filter='^BedFile/' --benchmark_out="$out/engine_bedfile.csv"
fi
if [[ "${BENCH_DEMO:-0}" == "1" ]]; then
  echo "== (b) demo end to end"
  cmake --build "$build" -j "$jobs" --target sedpack
  rm -rf "$out/demo-run"
  /usr/bin/time -v "$build/bin/sedpack" run "$root/examples/demo.toml" --out "$out/demo-run" \
    --quiet 2>&1 | grep -E "Elapsed|User time|System time|Maximum resident"
fi
echo "CSV files in $out"
