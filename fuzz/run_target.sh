#!/usr/bin/env bash
# Runs one fuzz target for SECONDS over a scratch copy of its seed corpus:
#   run_target.sh TARGET_BINARY SEED_DIR SCRATCH_DIR SECONDS [libFuzzer options...]
# New inputs the fuzzer finds go to SCRATCH_DIR/corpus, never to SEED_DIR; a crash, leak, timeout
# or sanitizer report leaves its input in SCRATCH_DIR/artifacts/ and a non-zero exit status.
set -euo pipefail
bin="$1" seeds="$2" scratch="$3" seconds="$4"
shift 4
rm -rf "$scratch/corpus"
mkdir -p "$scratch/corpus" "$scratch/artifacts" "$scratch/work"
cp -r "$seeds/." "$scratch/corpus/"
# The targets write their temporary files under TMPDIR; keep them out of the shared /tmp root.
export TMPDIR="$scratch/work"
exec "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -print_final_stats=1 \
  -artifact_prefix="$scratch/artifacts/" "$@" "$scratch/corpus"
