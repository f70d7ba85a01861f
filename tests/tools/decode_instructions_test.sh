#!/usr/bin/env bash
# CI short form of tools/bench-decode-speed.sh (issue 13): gates on callgrind instruction counts
# and decoded messages, never on wall time.
#   decode_instructions_test.sh ARGONAUT
# - `argonaut` does not link PortAudio (it is opened with dlopen when a live command runs);
# - start-up: `listen` on 0.1 s of silence at 48 kHz costs at most kStartupMax instructions,
#   `listen --json --array` (4 microphones) on 0.1 s of 4-channel silence kArrayStartupMax;
# - decoding: `listen` on a 16-character message (48 kHz, `say`'s own file, 1.81 s) decodes it
#   exactly and costs at most kPerSecondMax instructions per second of audio beyond start-up.
# The bounds sit about 15 % above what this commit measures (16.7 M, 19.5 M and 1.37e7/s here; see
# docs/PERFORMANCE.md, "Decode speed and start-up") so that a regression fails, not a
# library update's drift.
set -euo pipefail
argonaut=$1
kStartupMax=19000000
kPerSecondMax=15500000
kArrayStartupMax=22500000
command -v valgrind >/dev/null || { echo "FAIL: valgrind missing (tools/install-deps.sh)"; exit 1; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

if ldd "$argonaut" | grep -q portaudio; then
  echo "FAIL: argonaut links libportaudio (start-up loads it and ALSA/JACK for every command)"
  exit 1
fi

/usr/bin/python3 - "$dir/silence.wav" <<'PY'
import sys, wave
with wave.open(sys.argv[1], "wb") as w:
    w.setnchannels(1); w.setsampwidth(2); w.setframerate(48000)
    w.writeframes(b"\0\0" * 4800)
with wave.open(sys.argv[1].replace("silence", "silence4"), "wb") as w:
    w.setnchannels(4); w.setsampwidth(2); w.setframerate(48000)
    w.writeframes(b"\0\0" * 4 * 4800)
PY
echo '{"mics": [[0.05, 0.05, 0], [-0.05, 0.05, 0], [-0.05, -0.05, 0], [0.05, -0.05, 0]]}' >"$dir/square.json"
text="speed test 12345"
"$argonaut" say --rate 48000 --out "$dir/msg.wav" "$text" 2>/dev/null
seconds=$(/usr/bin/python3 -c "import wave,sys; w=wave.open(sys.argv[1]); print(w.getnframes()/w.getframerate())" "$dir/msg.wav")

decoded=$("$argonaut" listen "$dir/msg.wav")
[ "$decoded" = "$text" ] || { echo "FAIL: decoded '$decoded', sent '$text'"; exit 1; }

count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$argonaut" listen "$@" 2>&1 >/dev/null |
    awk '/Collected :/ {print $4}'
}
start=$(count "$dir/silence.wav")
msg=$(count "$dir/msg.wav")
array_start=$(count --json --array "$dir/square.json" "$dir/silence4.wav")
per_s=$(awk -v a="$msg" -v b="$start" -v s="$seconds" 'BEGIN {printf "%.0f", (a - b) / s}')
echo "start-up: $start instructions (bound $kStartupMax)"
echo "start-up with --array (4 mics): $array_start instructions (bound $kArrayStartupMax)"
echo "decode: $per_s instructions per second of audio over $seconds s (bound $kPerSecondMax)"
fail=0
[ "$start" -le "$kStartupMax" ] || { echo "FAIL: start-up above its bound"; fail=1; }
[ "$array_start" -le "$kArrayStartupMax" ] || { echo "FAIL: --array start-up above its bound"; fail=1; }
[ "$per_s" -le "$kPerSecondMax" ] || { echo "FAIL: decode cost above its bound"; fail=1; }
exit $fail
