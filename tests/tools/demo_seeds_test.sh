#!/usr/bin/env bash
# argonaut demo over a few seeds (issue 14, the demo's robustness): each exits 0 with the five
# stages printed in order and ok. Seeds 3, 5 and 15 are regressions: 3 stopped 0.25 m from A
# and its way home ran the train into A and a wall (stage 5 backs away and hitches clear now),
# 5 drove B into a wall (the world threw): its bearings were taken as if heard at the call's
# first sample while B turned and drove (they belong to the call's middle now; and a bumper
# stops a robot at a wall), 15 stopped B 4 m short on two bearings (the demo seeks again after
# a stop on fewer than three).
#   demo_seeds_test.sh ARGONAUT OUT_DIR SEED...
set -euo pipefail
argonaut=$1
out=$2
shift 2
for seed in "$@"; do
  log=$(mktemp)
  code=0
  "$argonaut" demo --seed "$seed" --out-dir "$out/seed$seed" >"$log" 2>&1 || code=$?
  if [ "$code" -ne 0 ]; then
    echo "demo_seeds_test: seed $seed: exit $code, expected 0" >&2
    cat "$log" >&2
    rm -f "$log"
    exit 1
  fi
  n=0
  for stage in 1 2 3 4 5; do
    line=$(grep -n "^stage $stage of 5 ok" "$log" | head -1) || {
      echo "demo_seeds_test: seed $seed: stage $stage not printed ok" >&2
      cat "$log" >&2
      exit 1
    }
    at=${line%%:*}
    [ "$at" -gt "$n" ] || { echo "demo_seeds_test: seed $seed: stage $stage out of order" >&2; exit 1; }
    n=$at
  done
  grep "^stage 3\|^demo ok" "$log"
  rm -f "$log"
done
echo "demo_seeds_test: ok"
