#!/usr/bin/env bash
# The suite under load: runs the whole ctest suite N times in a row (default 3) while a CPU load
# keeps every core busy, and fails unless every run passes. Issue 9: "the suite must pass three
# times in a row while another build keeps both cores busy". docs/TESTING.md.
#   bash tools/stress-test.sh [--runs N] [--load spin|build] [--preset release] [-- CTEST ARGS]
# --load spin (default): one busy loop per core (nproc), at normal priority.
# --load build: a from-scratch build of argonaut at -j(nproc) in a scratch directory, restarted
#   whenever it finishes (no ccache), as "another build" on a developer's machine.
# The build under test must exist (cmake --build --preset <preset>). CI=true is passed through,
# so that a skipped test fails here as in CI.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=3 load=spin preset=release
ctest_args=()
while [ $# -gt 0 ]; do
  case $1 in
    --runs) runs=$2; shift 2 ;;
    --load) load=$2; shift 2 ;;
    --preset) preset=$2; shift 2 ;;
    --) shift; ctest_args=("$@"); break ;;
    *) echo "usage: stress-test.sh [--runs N] [--load spin|build] [--preset P] [-- CTEST ARGS]" >&2
       exit 2 ;;
  esac
done
case $load in spin|build) ;; *) echo "stress-test: --load spin or build" >&2; exit 2 ;; esac
[[ $runs =~ ^[1-9][0-9]*$ ]] || { echo "stress-test: --runs must be a positive integer" >&2; exit 2; }

cores=$(nproc)
pids=()
scratch=""
stop_load() {
  for p in "${pids[@]}"; do kill -- "-$p" 2>/dev/null || kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  [ -n "$scratch" ] && rm -rf "$scratch"
  pids=()
}
trap stop_load EXIT
set -m  # each load job in its own process group, so that stopping it stops its children
if [ "$load" = spin ]; then
  for _ in $(seq "$cores"); do
    ( while :; do :; done ) &
    pids+=($!)
  done
else
  scratch=$(mktemp -d "${TMPDIR:-/tmp}/argonaut_stress.XXXXXX")
  (
    while :; do
      rm -rf "$scratch/build"
      CCACHE_DISABLE=1 cmake -S . -B "$scratch/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
        -DARGONAUT_BUILD_TESTS=OFF >/dev/null 2>&1
      CCACHE_DISABLE=1 cmake --build "$scratch/build" -j "$cores" >/dev/null 2>&1 || true
    done
  ) &
  pids+=($!)
fi
set +m
echo "stress-test: load '$load' on $cores cores started (pids ${pids[*]}); $runs ctest runs"

failed=0
for i in $(seq "$runs"); do
  t0=$(date +%s)
  if ctest --preset "$preset" "${ctest_args[@]}" >"/tmp/argonaut_stress_run$i.log" 2>&1; then
    verdict=passed
  else
    verdict=FAILED
    failed=$((failed + 1))
  fi
  summary=$(grep -E "tests passed|tests failed" "/tmp/argonaut_stress_run$i.log" | tail -n1)
  echo "stress-test: run $i of $runs $verdict in $(( $(date +%s) - t0 )) s: $summary" \
       "(log /tmp/argonaut_stress_run$i.log; load average $(cut -d' ' -f1-3 /proc/loadavg))"
  if [ "$verdict" = FAILED ]; then
    grep -E "^\s+[0-9]+ - |\*\*\*Failed|Not Run|SKIPPED" "/tmp/argonaut_stress_run$i.log" || true
  fi
done
stop_load
if [ "$failed" -ne 0 ]; then
  echo "stress-test: $failed of $runs runs failed under load"
  exit 1
fi
echo "stress-test: all $runs runs passed under load"
