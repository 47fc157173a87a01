#!/bin/bash
# The robustness sweep of docs/validation.md ("The robustness sweep"): every case one at a
# time on one thread, each under a 90 s outer timeout (a hang is caught too). From the
# repository root:  bash docs/experiments/robustness-sweep/run.sh > sweep.log
# (FILTER=<regex> runs the matching cases only; `sweep list` names them all.)
set -u
cd "$(dirname "$0")/../../.."
cp docs/experiments/robustness-sweep/sweep.rs examples/sweep.rs
trap 'rm -f examples/sweep.rs' EXIT
cargo build --release --example sweep -q || exit 1
BIN=target/release/examples/sweep
for c in $($BIN list | grep -E "${FILTER:-.}"); do
  out=$(timeout -s KILL 90 $BIN "$c" 2>/dev/null); rc=$?
  if [ $rc -ne 0 ] && [ -z "$out" ]; then out="RESULT case=$c outcome=EXIT_rc$rc(hang_or_crash)"; fi
  echo "$out rc=$rc"
done
