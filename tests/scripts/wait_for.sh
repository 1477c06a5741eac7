# Sourced by the scripts: waiting on an event with a timeout that fails loudly.
# wait_for WHAT SECS COMMAND...: runs COMMAND every 50 ms until it succeeds. After SECS
# seconds it says what it waited for, shows the end of each log in $log (if set), stops
# the script's background jobs and exits 1.
wait_for() {
  local what=$1 secs=$2
  shift 2
  local end=$((SECONDS + secs))
  until "$@"; do
    if [ "$SECONDS" -ge "$end" ]; then
      echo "timed out after $secs s waiting for $what"
      [ -n "${log:-}" ] && tail -n 20 "$log"/*.out "$log"/*.err 2>/dev/null
      kill $(jobs -p) 2>/dev/null
      exit 1
    fi
    sleep 0.05
  done
}

# has_line FILE TEXT: FILE exists and holds TEXT.
has_line() { grep -q "$2" "$1" 2>/dev/null; }
