#!/bin/bash
# Runs one fuzz target for SECONDS (at nice 19, so builds and tests keep priority), stamping
# every libFuzzer line with the seconds elapsed, and reports when coverage last grew. A target
# counts as plateaued when no new coverage was found during the last quarter of the run.
# Built with -O -a: optimised, with debug assertions and overflow checks, so that an integer
# overflow (in kpe_node or a dependency) is a crash here rather than a silent wrap.
# New inputs go to $KPE_FUZZ_CORPUS/TARGET (default fuzz/grown/TARGET, outside git); the
# seeds in fuzz/corpus/TARGET are only read.
#   fuzz/run_plateau.sh TARGET SECONDS [TAG]   (log: fuzz/logs/TARGET.plateau[.TAG].log)
set -u
cd "$(dirname "$0")/.."
target="$1"; secs="$2"
export RUSTC_BOOTSTRAP=1
mkdir -p fuzz/logs
log="fuzz/logs/$target.plateau${3:+.$3}.log"
# The YAML-based targets get a dictionary of YAML syntax and of the names they parse.
dict=()
case "$target" in
  params_file|ros_args) cat fuzz/dicts/yaml.dict fuzz/dicts/params.dict >"fuzz/logs/$target.dict" ;;
  calibration) cat fuzz/dicts/yaml.dict fuzz/dicts/calibration.dict >"fuzz/logs/$target.dict" ;;
esac
[ -f "fuzz/logs/$target.dict" ] && dict=(-dict="fuzz/logs/$target.dict")
grown="${KPE_FUZZ_CORPUS:-fuzz/grown}/$target"
mkdir -p "$grown"
start=$(date +%s)
nice -n 19 cargo fuzz run -O -a "$target" "$grown" "fuzz/corpus/$target" -- -max_total_time="$secs" -max_len=65536 \
  -print_final_stats=1 "${dict[@]}" 2>&1 | while IFS= read -r line; do
    printf '%d %s\n' "$(( $(date +%s) - start ))" "$line"
  done >"$log"
# Lines look like "<t> #<execs> <kind> cov: <n> ft: <m> corp: ...".
awk -v secs="$secs" '
  $2 ~ /^#[0-9]+$/ && $4 == "cov:" {
    execs = substr($2, 2); cov = $5 + 0; ft = $7 + 0
    if (cov > last_cov) { last_cov = cov; cov_t = $1 }
    if (ft > last_ft) { last_ft = ft; ft_t = $1 }
  }
  /stat::number_of_executed_units:/ { execs = $3 }
  END {
    printf "%s: %s execs in %d s, cov %d (last grew at %d s), ft %d (last grew at %d s), %s\n",
      T, execs, secs, last_cov, cov_t, last_ft, ft_t,
      (secs - cov_t >= secs / 4) ? "plateaued" : "still growing"
  }' T="$target" "$log"
grep -E 'ERROR: |SUMMARY: |panicked' "$log" | head -5
