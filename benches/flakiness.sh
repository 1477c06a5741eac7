#!/bin/bash
# How often the DDS and fault tests pass under load: runs each test of the DDS, fault,
# security and Zenoh binaries N times, one at a time, while a busy loop holds the second core
# (as another job on a shared CI machine would), and prints "<test>: <passed> of N".
# usage: benches/flakiness.sh [N] [FILTER]   (N default 50; FILTER: only tests whose name
#        contains it). Needs what `cargo test --release` needs (root for the namespaces).
set -u
n=${1:-50}
filter=${2:-}
cd "$(dirname "$0")/.."
cargo test --release --no-run --test ros2_node --test wire_faults --test faults --test security --test zenoh >/dev/null 2>&1 || {
  echo "flakiness: the test binaries did not build" >&2
  exit 1
}
# The busy second core: a shell loop that never sleeps, stopped on exit.
(while :; do :; done) &
busy=$!
trap 'kill $busy 2>/dev/null' EXIT
for bin in ros2_node wire_faults faults security zenoh; do
  exe=$(ls -t target/release/deps/"$bin"-* | grep -v '\.d$' | head -n 1)
  for t in $("$exe" --list 2>/dev/null | sed -n 's/: test$//p'); do
    case "$t" in *"$filter"*) ;; *) continue ;; esac
    ok=0
    for _ in $(seq 1 "$n"); do
      "$exe" --exact "$t" --test-threads 1 >/dev/null 2>&1 && ok=$((ok + 1))
    done
    echo "$bin::$t: $ok of $n"
  done
done
