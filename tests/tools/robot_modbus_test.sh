#!/usr/bin/env bash
# `argonaut robot` driving a pair of Modbus RTU wheel drives (docs/ROBOT.md, docs/MOTION.md
# "Motor drivers"): the runtime's motion node commands motor_slave (a libmodbus peer playing two
# hub drives) over a socat pty pair while it seeks a simulated caller; the drives get enabled
# and set-points, their encoders come back as odometry, the wheels stop at the end; and
# `kill -9` of the runtime leaves the drives' watchdog to stop the wheels.
#   robot_modbus_test.sh ARGONAUT MOTOR_SLAVE
set -u
argonaut=${1:?usage: robot_modbus_test.sh ARGONAUT MOTOR_SLAVE}
slave_bin=${2:?usage: robot_modbus_test.sh ARGONAUT MOTOR_SLAVE}
if ! command -v socat >/dev/null; then
  [ "${CI:-}" = true ] && { echo "FAIL: socat not installed (CI=true: no skips)"; exit 1; }
  echo "SKIP: socat not installed"; exit 77
fi
tmp=$(mktemp -d "${TMPDIR:-/tmp}/argonaut_robot_modbus.XXXXXX")
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
pass() { echo "ok: $*"; }

socat pty,raw,echo=0,link="$tmp/bus" pty,raw,echo=0,link="$tmp/drive" 2>"$tmp/socat.err" &
pids+=($!)
for _ in $(seq 100); do [ -e "$tmp/bus" ] && [ -e "$tmp/drive" ] && break; sleep 0.05; done
"$slave_bin" --path "$tmp/drive" --map dual16 --unit 1 --watchdog-ms 500 \
  --status "$tmp/status" --quiet > "$tmp/slave.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [ -s "$tmp/status" ] && break; sleep 0.05; done

"$argonaut" robot --print-example sim | python3 -c "
import json, sys
c = json.load(sys.stdin)
c['audio']['simulated']['calls'] = 3
c['motor'] = {'driver': 'modbus', 'port': '$tmp/bus', 'baud': 115200, 'map': {
    'left': {'unit': 1, 'setpoint_register': 8208, 'encoder_register': 8224, 'direction': 1},
    'right': {'unit': 1, 'setpoint_register': 8209, 'encoder_register': 8226, 'direction': -1},
    'setpoint_unit_rpm': 0.1, 'control_register': 8192, 'enable_value': 1, 'stop_value': 2,
    'counts_per_rev': 4096, 'response_timeout_s': 0.5}}
json.dump(c, open('$tmp/robot.json', 'w'))"
"$argonaut" robot -c "$tmp/robot.json" --check >/dev/null || fail "--check refused the modbus config"
# A map with a typo is refused by --check, naming the key (exit 2).
python3 -c "
import json; c = json.load(open('$tmp/robot.json')); c['motor']['map']['conts_per_rev'] = 1
json.dump(c, open('$tmp/typo.json', 'w'))"
"$argonaut" robot -c "$tmp/typo.json" --check > /dev/null 2> "$tmp/typo.err"; rc=$?
[ $rc -eq 2 ] && grep -q "motor.map.conts_per_rev" "$tmp/typo.err" &&
  pass "--check: a typo in motor.map exits 2 naming motor.map.conts_per_rev" ||
  fail "--check of a bad map: exit $rc, $(cat "$tmp/typo.err")"

# The run: 3 calls, seeking; the drives must turn, report counts, and be stopped at the end.
"$argonaut" robot -c "$tmp/robot.json" --json --no-stdin --seconds 9 > "$tmp/run.jsonl" 2> "$tmp/run.err"
rc=$?
status() { cat "$tmp/status"; }
python3 - "$tmp/run.jsonl" "$tmp/status" "$rc" <<'PY' && pass "robot over Modbus: drives enabled, turned by the seeking behaviour, odometry from their encoders, stopped at the end" || fail "robot over Modbus (see above)"
import json, sys, time
events = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
rc = int(sys.argv[3])
def status():
    return dict(kv.split("=") for kv in open(sys.argv[2]).read().split())
ok = rc == 0
bearings = [e for e in events if e.get("event") == "bearing" and e.get("node") == "motion"]
if not bearings:
    print("no bearing reached the motion node"); ok = False
time.sleep(1.0)  # the drives ramp down after the runtime's zero set-points
s = status()
if int(s["writes"]) < 20:
    print("the drives got", s["writes"], "writes"); ok = False
if abs(float(s["cmd_rev_l"])) < 0.05 and abs(float(s["cmd_rev_r"])) < 0.05:
    print("the wheels never turned:", s); ok = False
if float(s["rpm_l"]) != 0 or float(s["rpm_r"]) != 0:
    print("the wheels still turn after the run:", s); ok = False
summary = [e for e in events if e.get("event") == "summary"]
if not summary:
    print("no summary"); ok = False
else:
    m, d = summary[-1]["motion"], summary[-1]["driver"]
    if d["readings"] < 50 or abs(m["x_m"]) + abs(m["y_m"]) < 0.05:
        print("odometry from the encoders did not follow:", summary[-1]); ok = False
errors = [e for e in events if e.get("event") == "stop" and e.get("reason") == "driver_fault"]
if errors:
    print("driver faults:", errors[:2]); ok = False
sys.exit(0 if ok else 1)
PY

# kill -9 mid-run: nobody tells the drives to stop; their watchdog (500 ms) does.
"$argonaut" robot -c "$tmp/robot.json" --json --no-stdin --seconds 30 > "$tmp/kill.jsonl" 2>&1 &
rp=$!
field() { tr ' ' '\n' < "$tmp/status" | sed -n "s/^$1=//p"; }
turning() { awk -v l="$(field rpm_l)" -v r="$(field rpm_r)" 'BEGIN { exit !(l != 0 || r != 0) }'; }
moving=0
for _ in $(seq 300); do  # up to 15 s: the first bearing, then the wheels turn
  turning && { moving=1; break; }
  sleep 0.05
done
kill -9 $rp; wait $rp 2>/dev/null
killed=$(date +%s.%N)
stopped=0
for _ in $(seq 100); do  # up to 5 s: 500 ms watchdog + the ramp + a loaded machine
  turning || { stopped=1; break; }
  sleep 0.05
done
if [ $moving -eq 1 ] && [ $stopped -eq 1 ]; then
  pass "kill -9 of the runtime while the wheels turn: the drives' watchdog stopped them ($(python3 -c "import time; print(round(time.time() - $killed, 2))") s)"
else
  fail "kill -9: moving=$moving stopped=$stopped; $(cat "$tmp/status")"
fi
[ $failures -eq 0 ] && echo "all robot+modbus checks passed"
exit $((failures > 0))
