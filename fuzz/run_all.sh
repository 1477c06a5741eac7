#!/bin/bash
# Runs every fuzz target for SECONDS (default 150), two at a time (this machine has 2 cores).
# The full corpora grow outside git, in $KPE_FUZZ_CORPUS/TARGET (default
# fuzz/grown/TARGET, ignored by git), seeded from the minimised seeds in fuzz/corpus/TARGET,
# which libFuzzer only reads; any crash is left in fuzz/artifacts/. Stable Rust with
# RUSTC_BOOTSTRAP=1 stands in for nightly, as cargo fuzz needs its -Z flags. To refresh the
# seeds from a grown corpus: fuzz/minimise_seeds.sh TARGET.
#   fuzz/run_all.sh [SECONDS]
set -u
cd "$(dirname "$0")/.."
secs="${1:-150}"
grown="${KPE_FUZZ_CORPUS:-fuzz/grown}"
export RUSTC_BOOTSTRAP=1
run() {
  mkdir -p "$grown/$1"
  cargo fuzz run -O -a "$1" "$grown/$1" "fuzz/corpus/$1" -- -max_total_time="$secs" -max_len=65536 -print_final_stats=1 \
    >"fuzz/logs/$1.log" 2>&1
  echo "$1: exit $? $(grep -E '^#[0-9]+' "fuzz/logs/$1.log" | tail -1)"
}
mkdir -p fuzz/logs
cargo fuzz build -O -a >/dev/null 2>&1 || { echo "cargo fuzz build failed"; exit 1; }
run cdr_inputs & run mcap_input & wait
run params_file & run ros_args & wait
run calibration
