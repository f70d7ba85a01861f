#!/usr/bin/env bash
# Issue 14's live pair as a benchmark (not in ctest; docs/PERFORMANCE.md's issue 14 rows quote
# the figures with this command): two `argonaut robot` processes with phonemes.link on one
# private PulseAudio null sink, each sending N acknowledged messages to the other (all queued at
# once: "say N text" on each one's standard input), each hearing both speakers on the sink's
# monitor. Prints, per robot, delivered / failed / received (distinct) / transmissions /
# retries / duplicates (retries acked again, never delivered twice) / self_heard / deferred_busy
# and the xrun counters, and the wall time. One run, never repeated.
#   tools/bench-robot-link.sh [N] [--argonaut BIN] [--keep DIR]
# N: messages each way (default 50: 100 messages in all). Target (issue 14): 100 of 100
# delivered, none twice, none decoded by the sender from its own speaker.
# --keep DIR keeps the robots' logs (o1, o2: JSON lines; e1, e2: standard error).
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
argonaut=$here/build/release/tools/argonaut/argonaut
n=50
while [ $# -gt 0 ]; do
  case $1 in
    --argonaut) argonaut=$2; shift 2 ;;
    --keep) export ROBOT_LINK_KEEP=$2; shift 2 ;;
    *) n=$1; shift ;;
  esac
done
exec bash "$here/tests/tools/robot_link_test.sh" "$argonaut" "$n" --bench
