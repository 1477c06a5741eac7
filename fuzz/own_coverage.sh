#!/bin/bash
# Lines of kpe_node's own source (src/) that a corpus reaches, from an instrumented build of
# the fuzz target: a plateau measure that, unlike libFuzzer's `cov`, ignores the parsers'
# dependencies (serde_yaml, the mcap crate). Needs `rustup component add llvm-tools-preview`.
#   fuzz/own_coverage.sh TARGET [CORPUS_DIR]     (default fuzz/corpus/TARGET)
set -eu
cd "$(dirname "$0")/.."
target="$1"; corpus="${2:-fuzz/corpus/$1}"
export RUSTC_BOOTSTRAP=1
llvm="$(rustc --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/bin"
cargo fuzz coverage "$target" "$corpus" >"fuzz/logs/$target.coverage.log" 2>&1
bin="target/x86_64-unknown-linux-gnu/coverage/x86_64-unknown-linux-gnu/release/$target"
"$llvm/llvm-cov" export -summary-only "$bin" \
  -instr-profile="fuzz/coverage/$target/coverage.profdata" \
  --ignore-filename-regex='(\.cargo|rustc|fuzz_targets)' |
  python3 -c '
import json, sys
d = json.load(sys.stdin)["data"][0]
t = d["totals"]["lines"]
print("%s (%s, %s inputs): own lines reached %d of %d"
      % (sys.argv[1], sys.argv[2], sys.argv[3], t["covered"], t["count"]))
for f in d["files"]:
    l = f["summary"]["lines"]
    if l["covered"]:
        name = f["filename"].split("/src/", 1)[-1]
        print("  %s: %d/%d" % (name, l["covered"], l["count"]))
' "$target" "$corpus" "$(ls "$corpus" | wc -l)"
