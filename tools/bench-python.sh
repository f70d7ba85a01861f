#!/usr/bin/env bash
# The Python bindings' benchmark (issue 12; not a unit test, figures in docs/PERFORMANCE.md):
#  - push overhead: Receiver.push of a 256-sample float32 block at 48 kHz from Python against
#    phonemes::Receiver::process from C++ (tests/bench/bench_python_push.cpp), each the median
#    over 1000 batches of 100 calls (1e5 calls) on the same kind of stream;
#  - one-shot decode of a 10 s signal from numpy (default profile), as a multiple of real time
#    (the best of 15 runs), beside the C++ decode_buffer on the same kind of signal;
#  - the binding's fixed cost: the median push of an empty block.
#   bash tools/bench-python.sh [build-dir]      (default build/release; builds what it needs)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
cmake --build "$build" -j2 --target argonaut_python bench_python_push >/dev/null
# The machine may be shared: each side runs 3 times and the lowest median counts (load only
# ever adds time).
cpp=1e9
cpp_decode=0
for _ in 1 2 3; do
  out=$("$build/tests/bench/bench_python_push")
  cpp=$(awk -v a="$cpp" '/cpp_push_ns/ {print ($2 < a ? $2 : a)}' <<<"$out")
  cpp_decode=$(awk -v a="$cpp_decode" '/cpp_decode_x/ {print ($2 > a ? $2 : a)}' <<<"$out")
done
PYTHONPATH="$build/python" CPP_PUSH_NS="$cpp" CPP_DECODE_X="$cpp_decode" /usr/bin/python3 - <<'PY'
import os
import statistics
import time

import numpy as np

from argonaut import phonemes

RATE = 48000.0
msg = phonemes.synthesize("benchmark", rate_hz=RATE)
stream = np.concatenate([msg, np.zeros(int(RATE), dtype=np.float32)])
stream = (stream + np.random.default_rng(1).normal(0, 0.01, stream.size)).astype(np.float32)
blocks = [stream[i:i + 256] for i in range(0, stream.size - 256, 256)]
rx = phonemes.Receiver("default", RATE)
push = rx.push
for i in range(10000):  # warm-up
    push(blocks[i % len(blocks)])
py_ns = float("inf")
k = 0
for _ in range(3):
    batch_ns = []
    for _ in range(1000):
        t0 = time.perf_counter_ns()
        for _ in range(100):
            push(blocks[k])
            k = k + 1 if k + 1 < len(blocks) else 0
        batch_ns.append((time.perf_counter_ns() - t0) / 100)
    py_ns = min(py_ns, statistics.median(batch_ns))
cpp_ns = float(os.environ["CPP_PUSH_NS"])
print(f"push 256 float32 @ 48 kHz: python {py_ns:.0f} ns, C++ {cpp_ns:.0f} ns, "
      f"overhead {py_ns - cpp_ns:.0f} ns per call (median of 1000 x 100 calls, lowest of 3 runs)")

# 10 s holding one message in noise, as the C++ side (and bench_phonemes --section speed).
# The binding's fixed cost alone: a push of an empty block (the C++ receiver returns at once),
# so the figure does not carry the noise of two ~10 us medians on a busy machine.
empty = np.zeros(0, dtype=np.float32)
batch_ns = []
for _ in range(1000):
    t0 = time.perf_counter_ns()
    for _ in range(100):
        push(empty)
    batch_ns.append((time.perf_counter_ns() - t0) / 100)
print(f"push of an empty block (dispatch, checks, result list): {statistics.median(batch_ns):.0f} ns")

rng = np.random.default_rng(2)
x = np.zeros(int(10 * RATE), dtype=np.float32)
x[int(RATE):int(RATE) + msg.size] = msg
x = (x + rng.normal(0, 0.01, x.size)).astype(np.float32)
best = float("inf")
for _ in range(15):  # as the C++ side: best of 5, 3 runs
    t0 = time.perf_counter()
    frames = phonemes.decode(x, RATE)
    best = min(best, time.perf_counter() - t0)
print(f"decode 10 s @ 48 kHz from numpy: {best * 1000:.1f} ms, {10 / best:.0f}x real time "
      f"({sum(f.ok for f in frames)} frame ok); C++ decode_buffer on the same kind of signal: "
      f"{float(os.environ['CPP_DECODE_X']):.0f}x (best of 15 each)")
PY
