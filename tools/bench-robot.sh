#!/usr/bin/env bash
# The robot runtime's hearing pipeline against its targets (issue 10; not in ctest, the figures
# are in docs/PERFORMANCE.md with this command):
#   - 4 microphones at 48 kHz, decode + bearing, at most 25 % of one core (CPU time over the
#     input's duration);
#   - the same frames and bearings as `argonaut listen --array` on the same audio.
#
#   tools/bench-robot.sh [--minutes M] [--seed S] [--argonaut BIN]
#
# The input: M minutes (default 10) of robot B's 4-channel audio from `argonaut demo` (heard-B.wav:
# the robots talk, and A calls every 3 s through a reverberant room while B drives toward it), the
# demo's seeds S, S+1, ... concatenated until M minutes are reached. `argonaut robot` hears it from a file (no pacing,
# so CPU time is the pipeline's and the bus's, not waiting) with one hearing node and one
# motion node over the loopback bus; `argonaut listen --array --json` hears the same file. The
# two lists of (start_s, from, to, text) and the bearings are compared.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
argonaut=$here/build/release/tools/argonaut/argonaut
minutes=10
seed=1
while [ $# -gt 0 ]; do
  case $1 in
    --minutes) minutes=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --argonaut) argonaut=$2; shift 2 ;;
    *) echo "usage: $0 [--minutes M] [--seed S] [--argonaut BIN]" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d "${TMPDIR:-/tmp}/argonaut_bench_robot.XXXXXX")
[ -n "${KEEP:-}" ] || trap 'rm -rf "$work"' EXIT

# M minutes of B's audio: demo runs with successive seeds, concatenated.
parts=()
total=0
s=$seed
while python3 -c "import sys; sys.exit(0 if $total < $minutes * 60 else 1)"; do
  "$argonaut" demo --seed "$s" --out-dir "$work/demo$s" --quiet >/dev/null 2>&1 || true
  [ -f "$work/demo$s/heard-B.wav" ] || { echo "bench-robot: demo --seed $s wrote no heard-B.wav" >&2; exit 1; }
  parts+=("$work/demo$s/heard-B.wav")
  total=$(python3 -c "import wave; w = wave.open('$work/demo$s/heard-B.wav'); print($total + w.getnframes() / w.getframerate())" 2>/dev/null ||
          soxi -D "$work/demo$s/heard-B.wav" | python3 -c "import sys; print($total + float(sys.stdin.read()))")
  s=$((s + 1))
done
sox "${parts[@]}" "$work/input.wav"
duration=$(soxi -D "$work/input.wav")
echo "bench-robot: input $work/input.wav, $(soxi -c "$work/input.wav") channels, ${duration} s, ${#parts[@]} demo runs"

# The robot: robot-sim.json with the file as its audio, not paced.
"$argonaut" robot --print-example sim | python3 -c "
import json, sys
c = json.load(sys.stdin)
c['audio'] = {'source': 'file', 'file': '$work/input.wav', 'realtime': False,
              'capture': {'device': 'default', 'rate_hz': 48000, 'channels': 4}}
json.dump(c, open('$work/robot.json', 'w'), indent=1)"
"$argonaut" robot -c "$work/robot.json" --check >/dev/null
/usr/bin/time -f "%U %S %e %M" -o "$work/robot.time" \
  "$argonaut" robot -c "$work/robot.json" --json --no-stdin > "$work/robot.jsonl"
/usr/bin/time -f "%U %S %e %M" -o "$work/listen.time" \
  "$argonaut" listen --json --array <(python3 -c "
import json; print(json.dumps(json.load(open('$work/robot.json'))['array']))") "$work/input.wav" \
  > "$work/listen.jsonl"

python3 - "$work" "$duration" <<'PY'
import json, sys
work, duration = sys.argv[1], float(sys.argv[2])
def times(name):
    u, s, e, m = open(f"{work}/{name}.time").read().split()
    return float(u) + float(s), float(e), int(m)
robot = [json.loads(l) for l in open(f"{work}/robot.jsonl") if l.startswith("{")]
heard = [e for e in robot if e.get("node") == "hearing" and e.get("event") == "heard" and e.get("ok")]
bearings = [e for e in robot if e.get("node") == "hearing" and e.get("event") == "bearing"]
listen = [json.loads(l) for l in open(f"{work}/listen.jsonl") if l.startswith("{")]
lok = [e for e in listen if e.get("ok") and "start_s" in e]
rf = [(round(e["start_s"], 3), e["from"], e["to"], e["text"]) for e in heard]
lf = [(round(e["start_s"], 3), e["from"], e["to"], e["text"]) for e in lok]
same_frames = rf == lf
# bearings: the robot prints 0.1 degree, listen 0.01, both rounded from the same estimate, so
# they agree within 0.05 + 0.005 degrees
rb = [e["azimuth_deg"] for e in bearings]
lb = [e["bearing_deg"] for e in lok if e.get("bearing_deg") is not None]
same_bearings = len(rb) == len(lb) and all(abs(a - b) <= 0.0551 for a, b in zip(rb, lb))
cpu, wall, rss = times("robot")
lcpu, lwall, lrss = times("listen")
print(f"robot runtime: {len(heard)} messages, {len(bearings)} bearings; CPU {cpu:.2f} s over "
      f"{duration:.1f} s of audio = {100 * cpu / duration:.2f} % of one core (target <= 25 %); "
      f"wall {wall:.1f} s, peak RSS {rss / 1024:.1f} MiB")
print(f"listen --array: {len(lok)} messages; CPU {lcpu:.2f} s = {100 * lcpu / duration:.2f} % of one core; "
      f"peak RSS {lrss / 1024:.1f} MiB")
print(f"same frames as listen --array: {'yes' if same_frames else 'NO'}; "
      f"same bearings (0.1 deg): {'yes' if same_bearings else 'NO'}")
if not same_frames:
    print("  robot only:", sorted(set(rf) - set(lf))[:5])
    print("  listen only:", sorted(set(lf) - set(rf))[:5])
sys.exit(0 if same_frames and same_bearings and cpu / duration <= 0.25 else 1)
PY
