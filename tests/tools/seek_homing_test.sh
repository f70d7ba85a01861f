#!/usr/bin/env bash
# The closed homing loop on the audio path (issue 14, CI short form of tools/bench-homing.sh):
# `argonaut seek --scene N` for a few fixed scenes, asserting every stage of the log (the call,
# the bearing heard, the estimate, the stop, the arrival) and the figures of the homing line:
# within 0.3 m of the stop circle, path <= 1.3 x (start - stop), turning <= initial turn + 180
# degrees, never within the robot's radius (0.2 m) of a wall, the first turn toward the caller
# <= 150 ms after the call's last sample.
# Usage: seek_homing_test.sh path/to/argonaut SEED...
set -u
A=$1
shift
fails=0
fail() {
  echo "FAIL: $*" >&2
  fails=$((fails + 1))
}
for n in "$@"; do
  log=$("$A" seek --scene "$n" --metrics --max-time 60)
  rc=$?
  [ "$rc" -eq 0 ] || fail "scene $n: exit $rc"
  for stage in "robot A says" "B heard 'B, come to me' from 1" "motion: caller estimated at" \
               "B stops" "B arrived"; do
    grep -q "$stage" <<<"$log" || fail "scene $n: no '$stage' line"
  done
  line=$(grep '^homing:' <<<"$log")
  [ -n "$line" ] || { fail "scene $n: no homing line"; continue; }
  echo "$line"
  awk -v n="$n" '
    function f(k) { for (i = 1; i < NF; ++i) if ($i == k) return $(i + 1) + 0; return -1 }
    { bad = ""
      if (f("stopped") != 1) bad = bad " not stopped"
      if (f("final_error") > 0.3) bad = bad " final error " f("final_error") " m > 0.3"
      if (f("path_ratio") > 1.3) bad = bad " path ratio " f("path_ratio") " > 1.3"
      if (f("turning") > f("initial_turn") + 180) bad = bad " turning " f("turning") " deg > initial + 180"
      if (f("min_wall") < 0.2) bad = bad " wall " f("min_wall") " m < 0.2"
      if (f("latency_ms") < 0 || f("latency_ms") > 150) bad = bad " latency " f("latency_ms") " ms"
      if (bad != "") { print "FAIL: scene " n ":" bad > "/dev/stderr"; exit 1 } }' <<<"$line" ||
    fails=$((fails + 1))
done
[ "$fails" -eq 0 ] || { echo "$fails failure(s)" >&2; exit 1; }
echo "homing: all scenes passed"
