#!/usr/bin/env bash
# Decode speed and start-up of the phonemes receiver (issue 13; figures in docs/PERFORMANCE.md,
# "Decode speed and start-up"). Not a unit test: wall times depend on the machine's load.
#   bash tools/bench-decode-speed.sh [build-dir] [runs]   (default build/release, 20 runs)
# Corpora (48 kHz mono, 16-bit, 16-character random messages at half scale in white noise of
# RMS 0.01, made by `argonaut say` and numpy from the seeds below, so every run sees the same
# files): 0.1 s of noise (start-up), 3 s holding one message, 60 s holding 20, 10 s holding one.
# Reports, per file: the whole process `argonaut listen FILE` as a multiple of real time, from
# its wall time (the best of `runs`: load only ever adds time) and from its CPU time (perf stat
# task-clock, mean of `runs`; on a loaded machine the process waits for a core, so this is the
# figure to compare), and callgrind's instruction count (stable under load), with instructions
# per second of audio after the 0.1 s file's start-up is taken off;
# then the library's one-shot decode of 10 s (bench_phonemes --section oneshot) both ways.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
runs=${2:-20}
cmake --build "$build" -j2 --target argonaut bench_phonemes >/dev/null
argonaut="$PWD/$build/tools/argonaut/argonaut"
bench="$PWD/$build/tests/bench/bench_phonemes"
command -v valgrind >/dev/null || { echo "bench-decode-speed: valgrind is needed" >&2; exit 1; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

# name seconds messages seed
corpora="start 0.1 0 3
short 3 1 1
long 60 20 2
ten 10 1 4"
while read -r name seconds messages seed; do
  /usr/bin/python3 - "$argonaut" "$dir/$name.wav" "$seconds" "$messages" "$seed" \
    >"$dir/$name.txt" <<'PY'
import os, subprocess, sys, wave
import numpy as np
argonaut, out, seconds, messages, seed = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
rate = 48000
rng = np.random.default_rng(seed)
signal = np.zeros(int(round(seconds * rate)))
letters = list("abcdefghijklmnopqrstuvwxyz0123456789")
slot = len(signal) // max(messages, 1)
for i in range(messages):
    text = "".join(rng.choice(letters, 16))
    print(text)
    tmp = out + ".msg.wav"
    subprocess.run([argonaut, "say", "--rate", str(rate), "--out", tmp, text], check=True,
                   capture_output=True)
    with wave.open(tmp) as w:
        m = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2") / 32768.0
    os.remove(tmp)
    at = i * slot + int(rng.integers(0, max(1, slot - len(m))))
    signal[at:at + len(m)] += 0.5 * m
signal += rng.normal(0, 0.01, len(signal))
with wave.open(out, "wb") as w:
    w.setnchannels(1); w.setsampwidth(2); w.setframerate(rate)
    w.writeframes((np.clip(signal, -1, 1) * 32767).astype("<i2").tobytes())
PY
done <<<"$corpora"

instructions() {  # callgrind's total for one command
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null |
    awk '/Collected :/ {print $4}'
}
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
echo "| file | audio s | messages decoded / sent | x real time, wall (best) | x real time, CPU (perf task-clock) | instructions | per s of audio (start-up off) |"
echo "|---|---|---|---|---|---|---|"
start_ir=0
while read -r name seconds messages seed; do
  decoded=$("$argonaut" listen "$dir/$name.wav" | grep -cxFf "$dir/$name.txt" || true)
  best=1e9
  for _ in $(seq "$runs"); do
    t0=$(date +%s%N)
    "$argonaut" listen "$dir/$name.wav" >/dev/null
    t1=$(date +%s%N)
    best=$(awk -v a="$best" -v b="$(( (t1 - t0) / 1000 ))" 'BEGIN {print (b < a ? b : a)}')
  done
  cpu_ms=nan
  if command -v perf >/dev/null; then
    cpu_ms=$(perf stat -r "$runs" -x, -e task-clock "$argonaut" listen "$dir/$name.wav" 2>&1 \
      >/dev/null | awk -F, '/task-clock/ {print $1}')
  fi
  ir=$(instructions "$argonaut" listen "$dir/$name.wav")
  [ "$name" = start ] && start_ir=$ir
  awk -v n="$name" -v s="$seconds" -v d="$decoded" -v m="$messages" -v us="$best" -v ir="$ir" \
    -v st="$start_ir" -v cpu="$cpu_ms" 'BEGIN {
      per = (n == "start") ? "(start-up)" : sprintf("%.3g", (ir - st) / s);
      printf "| %s | %s | %d / %d | %.0fx (%.2f ms) | %.0fx (%.2f ms) | %.3g | %s |\n", n, s, d, m,
             s / (us / 1e6), us / 1000, s / (cpu / 1e3), cpu, ir, per }'
done <<<"$corpora"

echo
"$bench" --section oneshot --trials 15 | grep '^| default'
ir=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect='*decode_once*' \
  "$bench" --section oneshot --trials 1 2>&1 >/dev/null | awk '/Collected :/ {print $4}')
echo "one-shot decode of 10 s (first call in a process, receiver construction included): $ir instructions, $(awk -v i="$ir" 'BEGIN {printf "%.3g", i / 10}') per s of audio"
