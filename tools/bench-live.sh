#!/usr/bin/env bash
# Live-audio benchmarks of issue 10 (not in ctest; docs/AUDIO.md "Live audio in the CLI" quotes
# the figures with these commands).
#
#   tools/bench-live.sh loopback [--messages N] [--seconds S] [--argonaut BIN] [--keep DIR]
#       N messages (default 100) played one after another with `argonaut say --play` into a
#       private PulseAudio null sink, spread over S seconds (default 600), and decoded by ONE
#       `argonaut listen --live --json --seconds S+10` on the sink's monitor. Prints messages
#       played / decoded (each text is numbered, so a duplicate or a wrong text is counted as
#       wrong), the final overflows / underflows / frames_lost, say's output-underflow
#       warnings, and listen's CPU time and peak RSS.
#       Target (issue 10): 100 played, 100 decoded, 0 overflows, over 10 minutes.
#
#   tools/bench-live.sh stdin [--minutes M] [--every S] [--speed X] [--argonaut BIN]
#       A WAV stream of M minutes (default 60) of numbered messages (sox repeating a one-minute
#       chunk written by `argonaut say`) piped into `argonaut listen --json -`, with listen's
#       RSS sampled from /proc every S seconds (default 5). By default the stream is not paced:
#       an hour of audio goes through as fast as listen decodes it (about 5 s here); --speed X
#       paces it at X times real time (1: a real hour), so that RSS is sampled along the way.
#       Prints decoded / expected and the RSS samples (first, max, last).
#       Target (issue 10): RSS constant over a 1-hour stream.
#
# --keep DIR copies the run's files (listen's output, say's and listen's standard error, the
# PulseAudio log) to DIR.
# Short forms for a quick check: `loopback --messages 20 --seconds 120`, `stdin --minutes 5`.
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
argonaut=$here/build/release/tools/argonaut/argonaut
mode=${1:-}
shift || true
messages=100
seconds=600
minutes=60
every=5
speed=0
keep=""
while [ $# -gt 0 ]; do
  case $1 in
    --messages) messages=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --minutes) minutes=$2; shift 2 ;;
    --every) every=$2; shift 2 ;;
    --speed) speed=$2; shift 2 ;;
    --keep) keep=$2; shift 2 ;;
    --argonaut) argonaut=$2; shift 2 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
[ -x "$argonaut" ] || { echo "no argonaut at $argonaut (build it, or --argonaut BIN)" >&2; exit 2; }
work=$(mktemp -d "${TMPDIR:-/tmp}/argonaut_bench_live.XXXXXX")
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  if [ -n "$keep" ]; then mkdir -p "$keep" && cp "$work"/*.out "$work"/*.err "$work"/*.log "$keep"/ 2>/dev/null; fi
  private_pulse_stop "$work"
  rm -rf "$work"
}
trap cleanup EXIT
cd "$work" || exit 1

# shellcheck source=../tests/support/private_pulse.sh
. "$here/tests/support/private_pulse.sh"
start_pulse() { private_pulse_start "$work" || exit 1; }

case $mode in
loopback)
  start_pulse
  listen_s=$((seconds + 10))
  echo "loopback: $messages messages over $seconds s, one listen --live --seconds $listen_s"
  /usr/bin/time -f "%U %S %M" -o listen.time \
    "$argonaut" listen --live --json --seconds "$listen_s" > live.out 2> live.err &
  lp=$!; pids+=("$lp")
  for _ in $(seq 600); do grep -q "listening on" live.err && break; sleep 0.05; done
  t0=$(date +%s.%N)
  : > say.err
  for i in $(seq "$messages"); do
    # Message i starts at i-1 intervals from t0 (say --play returns once it has played).
    due=$(echo "$t0 + ($i - 1) * $seconds / $messages" | bc -l)
    now=$(date +%s.%N)
    wait_s=$(echo "$due - $now" | bc -l)
    if [ "$(echo "$wait_s > 0" | bc)" = 1 ]; then sleep "$wait_s"; fi
    "$argonaut" say --play "bench message $(printf %03d "$i") of $messages" 2>> say.err ||
      echo "say $i: exit $?" >> say.err
  done
  wait $lp
  echo "listen exit $?"
  python3 - live.out say.err listen.time "$messages" <<'PY'
import json, sys
out, say_err, timef, n = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
lines = [json.loads(l) for l in open(out) if l.strip()]
final = lines[-1] if lines and "overflows" in lines[-1] else {}
texts = [l.get("text") for l in lines if l.get("ok")]
want = {f"bench message {i:03d} of {n}" for i in range(1, n + 1)}
right = set(texts) & want
wrong = [t for t in texts if t not in want]
damaged = sum(1 for l in lines if l.get("ok") is False)
err = open(say_err).read()
u, s, rss = open(timef).read().split()[-3:]
print(f"played {n}, decoded {len(right)} distinct right, {len(texts) - len(set(texts))} "
      f"duplicates, {len(wrong)} wrong, {damaged} damaged/incomplete reports")
print(f"listen: overflows {final.get('overflows')}, underflows {final.get('underflows')}, "
      f"frames_lost {final.get('frames_lost')}; CPU {float(u) + float(s):.1f} s; "
      f"peak RSS {int(rss) / 1024:.1f} MB")
print(f"say: {err.count('underflow')} output-underflow warnings, {err.count('exit')} failures")
PY
  grep -i "warning" live.err | head -5
  ;;
stdin)
  total_s=$((minutes * 60))
  echo "stdin: a $minutes-minute WAV stream into listen --json -, RSS every $every s"
  # One minute: 10 numbered messages, 6 s apart (a message ~1.5 s, then silence).
  parts=()
  for i in $(seq 10); do
    "$argonaut" say --out "m$i.wav" "stream message $i" 2>/dev/null
    sox "m$i.wav" "p$i.wav" pad 0 "$(echo "6 - $(soxi -D "m$i.wav")" | bc -l)" 2>/dev/null
    parts+=("p$i.wav")
  done
  sox "${parts[@]}" chunk.wav 2>/dev/null
  chunk_s=$(soxi -D chunk.wav)
  repeats=$(echo "($total_s / $chunk_s + 0.5) / 1" | bc)
  # The pacer: passes the stream on at `speed` times its byte rate (0: as fast as it comes).
  cat > pace.py <<'PY'
import sys, time
speed, rate = float(sys.argv[1]), float(sys.argv[2])
inp, out = sys.stdin.buffer, sys.stdout.buffer
t0, sent = time.monotonic(), 0
while True:
    b = inp.read(65536)
    if not b:
        break
    out.write(b); out.flush(); sent += len(b)
    if speed > 0:
        ahead = sent / (rate * speed) - (time.monotonic() - t0)
        if ahead > 0:
            time.sleep(ahead)
PY
  byte_rate=$(( $(soxi -r chunk.wav) * $(soxi -c chunk.wav) * 2 ))
  sox chunk.wav -b 16 -t wav - repeat $((repeats - 1)) 2>/dev/null | python3 pace.py "$speed" "$byte_rate" |
    /usr/bin/time -f "%U %S %M" -o listen.time "$argonaut" listen --json - > stream.out 2> stream.err &
  tp=$!  # /usr/bin/time, the last command of the pipeline; listen is its child
  pids+=("$tp")
  lp=""
  for _ in $(seq 100); do lp=$(pgrep -P "$tp" 2>/dev/null) && break; sleep 0.05; done
  : > rss.txt
  t0=$(date +%s)
  while [ -n "$lp" ] && kill -0 "$lp" 2>/dev/null; do
    rss=$(awk '/VmRSS/ {print $2}' "/proc/$lp/status" 2>/dev/null)
    [ -n "$rss" ] && echo "$(( $(date +%s) - t0 )) $rss" >> rss.txt
    sleep "$every"
  done
  wait
  python3 - stream.out rss.txt listen.time "$repeats" <<'PY'
import json, sys
out, rssf, timef, repeats = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
lines = [json.loads(l) for l in open(out) if l.strip()]
texts = [l.get("text") for l in lines if l.get("ok")]
want = [f"stream message {i}" for i in range(1, 11)] * repeats
rows = [tuple(map(int, l.split())) for l in open(rssf) if l.strip()]
u, s, peak = open(timef).read().split()[-3:]
print(f"decoded {len(texts)} of {len(want)} ({'same order' if texts == want else 'DIFFERENT'})")
if rows:
    kb = [r[1] for r in rows]
    print(f"RSS samples {len(rows)} over {rows[-1][0]} s wall: first {kb[0] / 1024:.1f} MB, "
          f"max {max(kb) / 1024:.1f} MB, last {kb[-1] / 1024:.1f} MB; peak (time) "
          f"{int(peak) / 1024:.1f} MB; CPU {float(u) + float(s):.1f} s")
    # After start-up (the first tenth of the run): constant memory means min == max here.
    steady = [r[1] for r in rows if r[0] >= rows[-1][0] / 10] or kb
    print(f"RSS after the first tenth: min {min(steady) / 1024:.2f} MB, max {max(steady) / 1024:.2f} MB "
          f"({len(steady)} samples)")
PY
  ;;
*)
  sed -n '2,25p' "$0"
  exit 2
  ;;
esac
