#!/usr/bin/env bash
# `argonaut robot` end to end (issue 10):
#  1. --check: the shipped examples pass (exit 0); bad configs exit 2 naming the key; an
#     unreadable one exits 1; nothing is started.
#  2. One process (hearing + motion on a loopback bus) and two processes (hearing in one, motion
#     in another, joined by a socat pty pair, then by TCP) on the same simulated audio give the
#     same events in the same order (and so do three: hearing, motion and a central node that
#     logs the motion node's status, over two pty pairs): the hearing node's heard/bearing events, and the motion node's heard/bearing
#     events (each bearing with whether seeking accepted it and the phase it left it in).
#  3. An e-stop from the shell over the bus (`argonaut robot --estop`, then --reset; reliable to
#     the motion node, which acknowledges it) stops the motion node with reason estop, latched
#     until the reset.
#  4. "estop"/"reset"/"quit" on standard input; SIGTERM stops cleanly (exit 0, wheels to zero).
# Usage: robot_test.sh ARGONAUT SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
command -v socat >/dev/null || { echo "robot_test: socat is required (tools/install-deps.sh)"; exit 1; }
command -v python3 >/dev/null || { echo "robot_test: python3 is required"; exit 1; }
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "robot_test: FAIL: $*"; exit 1; }
wait_for() {  # file pattern: until the file has a line matching it (a loaded machine: 30 s)
  for _ in $(seq 300); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  fail "timed out waiting for '$2' in $1"
}

# --- 1. --check ---------------------------------------------------------------------------
for f in "$src"/tools/examples/robot-*.json; do
  "$bin" robot -c "$f" --check >/dev/null || fail "--check $f"
  name=$(basename "$f" .json)
  "$bin" robot --print-example "${name#robot-}" | cmp -s - "$f" ||
    fail "--print-example ${name#robot-} differs from $f"
done
bad() {  # bad JSON-edit expected-message
  python3 - "$src/tools/examples/robot-sim.json" "$tmp/bad.json" "$1" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
exec(sys.argv[3])
json.dump(c, open(sys.argv[2], "w"))
PY
  set +e
  out=$("$bin" robot -c "$tmp/bad.json" --check 2>&1)
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "expected exit 2 for [$1], got $rc: $out"
  [[ "$out" == *"$2"* ]] || fail "expected '$2' for [$1], got: $out"
}
bad 'c["buses"][0]["baud"] = 9600' 'buses[0].baud: unknown key'
bad 'c["safety"]["heartbeat_stale_s"] = -1' 'safety.heartbeat_stale_s: must be >= 0.01'
bad 'c["nodes"]["motion"]["buses"] = ["nope"]' "nodes.motion.buses[0]: no bus named 'nope'"
bad 'c["motor"]["driver"] = "steam"' "motor.driver: 'steam' is not one of modbus, sim"
bad 'c["phonemes"]["link"] = {}' 'phonemes.link: needs "audio": {"source": "live"}'
bad 'c["phonemes"]["link"] = {"max_attempts": 0}' 'phonemes.link.max_attempts: must be >= 1'
bad 'c["behaviour"]["teleop"] = {}' 'behaviour.teleop: is only for "kind": "teleop"'
bad 'c["behaviour"] = {"kind": "teleop", "teleop": {"twist_valid_s": 0}}' 'behaviour.teleop.twist_valid_s: must be'
set +e
"$bin" robot -c "$tmp/missing.json" --check 2>/dev/null
rc=$?
set -e
[ "$rc" -eq 1 ] || fail "a missing config must exit 1, got $rc"

# --- configs for the runs: short simulated audio, ptys in the temp dir ----------------------
python3 - "$src/tools/examples" "$tmp" <<'PY'
import json, sys
ex, tmp = sys.argv[1], sys.argv[2]
def load(n):
    return json.load(open(f"{ex}/{n}"))
# The caller straight ahead (bearing 0): seeking turns 0.4 rad aside to build a baseline, so the
# second call's bearing (open loop: rendered to the start pose) is some 20 degrees off the first,
# well inside seeking's 40-degree consistency gate however the processes' timing falls. (With
# the example's 79-degree bearing the robot turns about 40 degrees before the second call: on
# the gate, so acceptance would depend on timing, and the comparison would test the scheduler.)
sim = {"calls": 2, "first_call_s": 0.3, "period_s": 2.6, "tail_s": 0.6, "robot_yaw_deg": 148}
for name in ["robot-sim.json", "robot-hearing.json", "robot-motion.json"]:
    c = load(name)
    if "audio" in c:
        c["audio"]["simulated"].update(sim)
        # As fast as it decodes: the comparison is about the buses carrying the same events,
        # and a loaded machine (a process starved for seconds) must not change what seeking
        # accepts. The stdin and SIGTERM runs below use a real-time copy.
        c["audio"]["realtime"] = False
        if name == "robot-sim.json":
            rt = json.loads(json.dumps(c))
            rt["audio"]["realtime"] = True
            json.dump(rt, open(f"{tmp}/robot-sim-rt.json", "w"))
    for b in c.get("buses", []):
        if b["kind"] == "serial":
            b["path"] = f"{tmp}/pty-" + ("hearing" if "hearing" in name else "motion")
    c.setdefault("safety", {})["heartbeat_stale_s"] = 2.0  # a loaded machine must not trip it
    json.dump(c, open(f"{tmp}/{name}", "w"))
PY

events() {  # node kinds... < jsonl: the compared events, without their times
  python3 -c '
import json, sys
node, kinds = sys.argv[1], set(sys.argv[2:])
for line in sys.stdin:
    e = json.loads(line)
    if e.get("node") == node and e.get("event") in kinds:
        e.pop("t_s", None)
        print(json.dumps(e, sort_keys=True))
' "$@"
}

# --- 2. one process vs two processes ------------------------------------------------------
"$bin" robot -c "$tmp/robot-sim.json" --json --no-stdin > "$tmp/one.jsonl" || fail "one-process run"
socat pty,raw,echo=0,link="$tmp/pty-hearing" pty,raw,echo=0,link="$tmp/pty-motion" &
pids+=($!)
for _ in $(seq 50); do [ -e "$tmp/pty-motion" ] && [ -e "$tmp/pty-hearing" ] && break; sleep 0.1; done
[ -e "$tmp/pty-motion" ] || fail "socat made no pty pair"
"$bin" robot -c "$tmp/robot-motion.json" --json --no-stdin --seconds 7 > "$tmp/motion.jsonl" &
mpid=$!
pids+=($mpid)
wait_for "$tmp/motion.jsonl" '"event":"link".*"up":true'
"$bin" robot -c "$tmp/robot-hearing.json" --json --no-stdin > "$tmp/hearing.jsonl" || fail "hearing process"
wait "$mpid" || fail "motion process exit $?"

events hearing heard bearing < "$tmp/one.jsonl" > "$tmp/one-h.txt"
events hearing heard bearing < "$tmp/hearing.jsonl" > "$tmp/two-h.txt"
events motion heard bearing < "$tmp/one.jsonl" > "$tmp/one-m.txt"
events motion heard bearing < "$tmp/motion.jsonl" > "$tmp/two-m.txt"
[ "$(grep -c '"heard"' "$tmp/one-h.txt")" -ge 2 ] || fail "the one-process run heard fewer than 2 calls"
[ "$(grep -c '"accepted": true' "$tmp/one-m.txt")" -eq 2 ] ||
  fail "seeking did not accept both bearings: $(cat "$tmp/one-m.txt")"
diff "$tmp/one-h.txt" "$tmp/two-h.txt" || fail "hearing events differ between one and two processes"
diff "$tmp/one-m.txt" "$tmp/two-m.txt" || fail "motion events differ between one and two processes"
events motion stop < "$tmp/motion.jsonl" > "$tmp/two-stops.txt"
grep -qE '"reason": "(heartbeat_stale|link_lost)"' "$tmp/two-stops.txt" ||
  fail "the hearing process ended but the motion node did not stop for it: $(cat "$tmp/two-stops.txt")"
tail -n 1 "$tmp/two-stops.txt" | grep -q '"reason": "shutdown"' || fail "no shutdown stop last"

# --- 2b. the same two processes over TCP (motion listens, hearing connects) ------------------
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
python3 - "$tmp" "$port" <<'PY'
import json, sys
tmp, port = sys.argv[1], int(sys.argv[2])
for name, listen in (("robot-hearing", False), ("robot-motion", True)):
    c = json.load(open(f"{tmp}/{name}.json"))
    c["buses"] = [{"name": "link", "kind": "tcp", "host": "127.0.0.1", "port": port, "listen": listen}]
    json.dump(c, open(f"{tmp}/{name}-tcp.json", "w"))
PY
"$bin" robot -c "$tmp/robot-motion-tcp.json" --json --no-stdin --seconds 7 > "$tmp/motion-tcp.jsonl" &
mpid=$!
pids+=($mpid)
sleep 0.3  # the hearing side retries its connect for 10 s, so no race here
"$bin" robot -c "$tmp/robot-hearing-tcp.json" --json --no-stdin > "$tmp/hearing-tcp.jsonl" || fail "hearing process (tcp)"
wait "$mpid" || fail "motion process (tcp) exit $?"
events hearing heard bearing < "$tmp/hearing-tcp.jsonl" > "$tmp/tcp-h.txt"
events motion heard bearing < "$tmp/motion-tcp.jsonl" > "$tmp/tcp-m.txt"
diff "$tmp/one-h.txt" "$tmp/tcp-h.txt" || fail "hearing events differ between one process and two over TCP"
diff "$tmp/one-m.txt" "$tmp/tcp-m.txt" || fail "motion events differ between one process and two over TCP"

# --- 2c. three processes: hearing -pty- motion -pty- central (the central node logs the motion
#     node's status broadcasts) ----------------------------------------------------------------
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
m = json.load(open(f"{tmp}/robot-motion.json"))
m["buses"].append({"name": "central", "kind": "serial", "path": f"{tmp}/pty-motion-c"})
m["nodes"]["motion"]["buses"].append("central")
del m["nodes"]["central"]
json.dump(m, open(f"{tmp}/robot-motion-3.json", "w"))
c = {"robot": {"name": "B", "address": "2"},
     "buses": [{"name": "link", "kind": "serial", "path": f"{tmp}/pty-central"}],
     "nodes": {"central": {"address": "2.3", "buses": ["link"], "telemetry_port": 0}}}
json.dump(c, open(f"{tmp}/robot-central.json", "w"))
PY
socat pty,raw,echo=0,link="$tmp/pty-motion-c" pty,raw,echo=0,link="$tmp/pty-central" &
pids+=($!)
for _ in $(seq 50); do [ -e "$tmp/pty-central" ] && [ -e "$tmp/pty-motion-c" ] && break; sleep 0.1; done
"$bin" robot -c "$tmp/robot-central.json" --json --no-stdin --seconds 10 > "$tmp/central3.jsonl" &
cpid=$!
pids+=($cpid)
wait_for "$tmp/central3.jsonl" '"event":"link".*"up":true'
"$bin" robot -c "$tmp/robot-motion-3.json" --json --no-stdin --seconds 7 > "$tmp/motion3.jsonl" &
mpid=$!
pids+=($mpid)
wait_for "$tmp/motion3.jsonl" '"event":"start"'
sleep 0.3
"$bin" robot -c "$tmp/robot-hearing.json" --json --no-stdin > "$tmp/hearing3.jsonl" || fail "hearing process (3)"
wait "$mpid" || fail "motion process (3) exit $?"
wait "$cpid" || fail "central process (3) exit $?"
events hearing heard bearing < "$tmp/hearing3.jsonl" > "$tmp/three-h.txt"
events motion heard bearing < "$tmp/motion3.jsonl" > "$tmp/three-m.txt"
diff "$tmp/one-h.txt" "$tmp/three-h.txt" || fail "hearing events differ between one process and three"
diff "$tmp/one-m.txt" "$tmp/three-m.txt" || fail "motion events differ between one process and three"
events central status < "$tmp/central3.jsonl" > "$tmp/three-c.txt"
grep -q '"phase": "bearing_only"' "$tmp/three-c.txt" ||
  fail "the central node did not see the motion node seek: $(cat "$tmp/three-c.txt")"
tail -n 1 "$tmp/three-c.txt" | grep -q '"reason": "shutdown"' ||
  fail "the central node did not see the motion node shut down: $(cat "$tmp/three-c.txt")"
grep -q '"event":"telemetry"' "$tmp/central3.jsonl" || fail "no telemetry server on the central node"

# --- 3. e-stop over the bus from the shell -------------------------------------------------
"$bin" robot -c "$tmp/robot-motion.json" --json --no-stdin --seconds 6 > "$tmp/estop.jsonl" &
mpid=$!
pids+=($mpid)
wait_for "$tmp/estop.jsonl" '"event":"link".*"up":true'
"$bin" robot -c "$tmp/robot-hearing.json" --estop > "$tmp/estop.said" || fail "--estop"
grep -q "e-stop acknowledged by 2.2" "$tmp/estop.said" || fail "--estop: $(cat "$tmp/estop.said")"
sleep 0.5
"$bin" robot -c "$tmp/robot-hearing.json" --reset > /dev/null || fail "--reset"
wait "$mpid" || fail "motion process (e-stop) exit $?"
events motion estop reset stop < "$tmp/estop.jsonl" > "$tmp/estop.txt"
python3 - "$tmp/estop.txt" <<'PY' || fail "e-stop sequence: $(cat "$tmp/estop.txt")"
import json, sys
ev = [json.loads(l) for l in open(sys.argv[1])]
kinds = [(e["event"], e.get("reason")) for e in ev]
i = kinds.index(("estop", "operator"))
assert ev[i]["source"] == "2", ev[i]
assert ("stop", "estop") in kinds[i:], kinds  # stopped for the e-stop
j = kinds.index(("reset", "operator"))
assert j > i, kinds
# latched: between the e-stop and the reset no other stop reason replaced it
assert all(k[0] != "go" for k in kinds[i:j]), kinds
PY

# --- 5. audio from a file: a stereo WAV (the same call on both channels) heard by a pair ------
"$bin" say --out "$tmp/call.wav" --from 1 --to 2 "B, come to me" >/dev/null 2>&1 || fail "say"
python3 - "$tmp/call.wav" "$tmp/stereo.wav" "$tmp/robot-sim.json" "$tmp/file.json" <<'PY'
import json, sys, wave
r = wave.open(sys.argv[1], "rb")
assert r.getnchannels() == 1 and r.getsampwidth() == 2
frames = r.readframes(r.getnframes())
w = wave.open(sys.argv[2], "wb")
w.setnchannels(2); w.setsampwidth(2); w.setframerate(r.getframerate())
w.writeframes(b"".join(frames[i:i + 2] * 2 for i in range(0, len(frames), 2)))
w.close()
c = json.load(open(sys.argv[3]))
c["array"] = {"mics": [[0, 0.05, 0], [0, -0.05, 0]]}
c["audio"] = {"source": "file", "file": sys.argv[2], "realtime": False}
json.dump(c, open(sys.argv[4], "w"))
PY
"$bin" robot -c "$tmp/file.json" --json --no-stdin > "$tmp/file.jsonl" || fail "file run"
grep -q '"event":"heard".*"text":"B, come to me"' "$tmp/file.jsonl" ||
  fail "the file's call was not heard: $(head -c 2000 "$tmp/file.jsonl")"
grep -q '"end"' "$tmp/file.jsonl" || fail "no end of input"
python3 - "$tmp/file.json" "$tmp/mono.json" "$tmp/call.wav" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c["audio"]["file"] = sys.argv[3]
json.dump(c, open(sys.argv[2], "w"))
PY
set +e
out=$("$bin" robot -c "$tmp/mono.json" --no-stdin 2>&1)
rc=$?
set -e
[ "$rc" -eq 1 ] || fail "a mono file for a 2-microphone array must exit 1, got $rc: $out"
[[ "$out" == *"has 1 channels but the array has 2 microphones"* ]] || fail "mono file: $out"

# --- 4. commands on standard input, SIGTERM -------------------------------------------------
{ sleep 1; echo estop; sleep 0.5; echo reset; sleep 0.5; echo quit; } |
  "$bin" robot -c "$tmp/robot-sim-rt.json" --json > "$tmp/stdin.jsonl" || fail "stdin run"
events motion estop reset stop < "$tmp/stdin.jsonl" > "$tmp/stdin.txt"
grep -q '"event": "estop"' "$tmp/stdin.txt" || fail "no estop from stdin: $(cat "$tmp/stdin.txt")"
grep -q '"reason": "estop"' "$tmp/stdin.txt" || fail "stdin estop did not stop"
grep -q '"event": "reset"' "$tmp/stdin.txt" || fail "no reset from stdin"
tail -n 1 "$tmp/stdin.jsonl" | grep -q '"summary"' || fail "quit did not end with a summary"

"$bin" robot -c "$tmp/robot-sim-rt.json" --json --no-stdin > "$tmp/term.jsonl" &
rpid=$!
sleep 1.5
kill -TERM "$rpid"
set +e
wait "$rpid"
rc=$?
set -e
[ "$rc" -eq 0 ] || fail "SIGTERM must exit 0, got $rc"
grep -q '"reason": "shutdown"' <(events motion stop < "$tmp/term.jsonl") || fail "SIGTERM: no shutdown stop"
tail -n 1 "$tmp/term.jsonl" | grep -q '"summary"' || fail "SIGTERM: no summary"
echo "robot_test: ok"
