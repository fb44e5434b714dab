#!/bin/sh
# run_fuzzer.sh FUZZER SCRATCH_DIR SEED_CORPUS_DIR SECONDS
# Runs one libFuzzer target for SECONDS of wall time over the committed seed corpus. New inputs
# go to SCRATCH_DIR (the seed folder is never written); a crash leaves its input as
# SCRATCH_DIR/crash-* (reproduce: FUZZER SCRATCH_DIR/crash-...) and fails the test.
set -eu
fuzzer=$1 scratch=$2 seeds=$3 seconds=$4
mkdir -p "$scratch/corpus"
exec "$fuzzer" "$scratch/corpus" "$seeds" \
  -max_total_time="$seconds" -timeout=10 -rss_limit_mb=3072 -max_len=8192 \
  -artifact_prefix="$scratch/" -print_final_stats=1
