#!/bin/bash
# Rewrites fuzz/corpus/TARGET (the seeds git keeps) as a small set of inputs, from the seeds
# and the grown corpus, that reaches every edge they reach: `cargo fuzz cmin` with
# libFuzzer's set-cover merge over edges alone (no hit counts, no comparison features, which
# would keep thousands of near-duplicates). Crash inputs stay in fuzz/artifacts/ untouched.
#   fuzz/minimise_seeds.sh TARGET
set -eu
cd "$(dirname "$0")/.."
target="$1"
grown="${KPE_FUZZ_CORPUS:-fuzz/grown}/$target"
export RUSTC_BOOTSTRAP=1
if [ -d "$grown" ]; then cp -n "$grown"/* "fuzz/corpus/$target/" 2>/dev/null || true; fi
before=$(ls "fuzz/corpus/$target" | wc -l)
cargo fuzz cmin -O -a -s none "$target" -- -use_counters=0 -use_cmp=0 -set_cover_merge=1 \
  >"fuzz/logs/$target.cmin.log" 2>&1
echo "$target: $before -> $(ls "fuzz/corpus/$target" | wc -l) seeds"
