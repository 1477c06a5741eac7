#!/bin/bash
# Runs every fuzz target for SECONDS (default 150), two at a time (this machine has 2 cores),
# growing the corpora in fuzz/corpus/ and leaving any crash in fuzz/artifacts/. Stable Rust
# with RUSTC_BOOTSTRAP=1 stands in for nightly, as cargo fuzz needs its -Z flags.
#   fuzz/run_all.sh [SECONDS]
set -u
cd "$(dirname "$0")/.."
secs="${1:-150}"
export RUSTC_BOOTSTRAP=1
run() {
  cargo fuzz run -O -a "$1" -- -max_total_time="$secs" -max_len=65536 -print_final_stats=1 \
    >"fuzz/logs/$1.log" 2>&1
  echo "$1: exit $? $(grep -E '^#[0-9]+' "fuzz/logs/$1.log" | tail -1)"
}
mkdir -p fuzz/logs
cargo fuzz build -O -a >/dev/null 2>&1 || { echo "cargo fuzz build failed"; exit 1; }
run cdr_inputs & run mcap_input & wait
run params_file & run ros_args & wait
run calibration
