#!/usr/bin/env bash
# Run a command N times beside busy loops (one per CPU), to shake out timing races; prints
# how many runs passed. The command runs as given (wrap it in scripts/isolated.sh if it
# starts ROS processes):
#   scripts/under_load.sh 10 scripts/isolated.sh python -m pytest -q -x tests/test_graph.py -k end_to_end
#   LOADERS=1 scripts/under_load.sh ...     # busy loops to run (default: the number of CPUs)
set -uo pipefail
if [[ $# -lt 2 || ! "$1" =~ ^[0-9]+$ ]]; then
  echo "usage: scripts/under_load.sh N COMMAND [ARG...]" >&2; exit 2
fi
runs=$1; shift
loaders=()
for _ in $(seq 1 "${LOADERS:-$(nproc)}"); do
  python3 -c "while True: pass" & loaders+=($!)
done
trap 'kill "${loaders[@]}" 2>/dev/null' EXIT
passed=0
for i in $(seq 1 "$runs"); do
  log=$(mktemp)
  if "$@" >"$log" 2>&1; then
    passed=$((passed + 1))
  else
    echo "run $i failed; its output: $log" >&2
    continue
  fi
  rm -f "$log"
done
echo "passed $passed of $runs"
[[ $passed == "$runs" ]]
