#!/usr/bin/env bash
# `argonaut robot` with a "fleet" section (issue 11), hermetic: the fleet plugin is a fake
# (tests/tools/fake_fleet_plugin.cpp, chosen with ARGONAUT_FLEET_PLUGIN) that writes the events
# it gets to a file and injects commands at given times, as a bridge's thread would.
#  1. Seeking (robot-sim.json, simulated caller): the fleet gets odom, heard, bearing, status
#     and level events (odom/level/status not on stdout); a twist is refused while seeking; an
#     e-stop from the fleet stops the wheels (reason estop, no "go" after it); say and goal are
#     refused with a reason (no link, no goal driving); the summary counts the commands.
#  2. Teleop (behaviour "teleop"): twists drive the robot forward (odometry x grows by what
#     0.2 m/s for the twists' span gives), the wheels stop once the last twist's valid-for
#     ran out (reason idle); after an e-stop a twist does not move the robot.
# Usage: robot_fleet_test.sh ARGONAUT FAKE_PLUGIN SOURCE_DIR
set -euo pipefail
bin=$1
plugin=$2
src=$3
command -v python3 >/dev/null || { echo "robot_fleet_test: python3 is required"; exit 1; }
tmp=$(mktemp -d)
trap "rm -rf $tmp" EXIT
fail() { echo "robot_fleet_test: FAIL: $*"; exit 1; }
export ARGONAUT_FLEET_PLUGIN=$plugin

config() {  # out-file python-edit
  python3 - "$src/tools/examples/robot-sim.json" "$1" "$2" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c["fleet"] = {"foxglove": {"port": 0}, "odom_rate_hz": 20}
exec(sys.argv[3])
json.dump(c, open(sys.argv[2], "w"))
PY
}

# --- 1. seeking: events out, twist refused, e-stop in ---------------------------------------
config "$tmp/seek.json" 'pass'
cat > "$tmp/seek.cmd" <<'EOF'
{"after_s": 1.0, "command": "twist", "v_m_s": 0.2, "omega_rad_s": 0}
{"after_s": 1.2, "command": "say", "to": 1, "text": "hello"}
{"after_s": 1.4, "command": "goal", "x_m": 1, "y_m": 0, "yaw_rad": 0}
{"after_s": 5.0, "command": "estop", "engage": true}
EOF
ARGONAUT_FAKE_FLEET_EVENTS=$tmp/seek.events ARGONAUT_FAKE_FLEET_COMMANDS=$tmp/seek.cmd \
  "$bin" robot -c "$tmp/seek.json" --json --no-stdin --seconds 7 > "$tmp/seek.out" ||
  fail "seek run: exit $?"
python3 - "$tmp/seek.out" "$tmp/seek.events" <<'PY' || fail "seek run (above)"
import json, sys
log = [json.loads(l) for l in open(sys.argv[1])]
fleet = [json.loads(l) for l in open(sys.argv[2])]
def check(ok, what):
    if not ok:
        print("FAIL:", what); sys.exit(1)
kinds = {e["event"] for e in fleet}
for k in ("odom", "heard", "bearing", "status", "level", "summary"):
    check(k in kinds, f"the fleet got {k} events (got {sorted(kinds)})")
check(not any(e["event"] in ("odom", "level", "status") for e in log),
      "odom/level/status stay off stdout without --log-telemetry")
odom = [e for e in fleet if e["event"] == "odom"]
check(len(odom) >= 7 * 20 * 0.5, f"odometry at about 20 Hz ({len(odom)} in 7 s)")
for e in odom:
    check(all(k in e for k in ("x_m", "y_m", "yaw_rad", "v_m_s", "omega_rad_s", "t_s")), f"odom {e}")
ref = [e for e in log if e["event"] == "refused"]
check([e["command"] for e in ref] == ["twist", "say", "goal"], f"refused twist, say, goal: {ref}")
check("teleop" in ref[0]["why"] and ref[0]["via"] == "fake", f"twist refused naming teleop: {ref[0]}")
check("phonemes.link" in ref[1]["why"], f"say refused: no link: {ref[1]}")
est = [i for i, e in enumerate(log) if e["event"] == "estop" and e["node"] == "motion"]
check(len(est) == 1, f"one e-stop reached the motion node: {est}")
t_e = log[est[0]]["t_s"]
check(any(abs(e["v_m_s"]) + abs(e["omega_rad_s"]) > 0.01 for e in odom if e["t_s"] < t_e),
      "the robot was driving before the e-stop")
after = log[est[0]:]
check(any(e["event"] == "stop" and e.get("reason") == "estop" for e in after), "stop reason estop")
check(not any(e["event"] == "go" for e in after), "no go after the e-stop")
late = [e for e in odom if e["t_s"] > t_e + 0.3]
check(late and all(abs(e["v_m_s"]) < 1e-3 and abs(e["omega_rad_s"]) < 1e-3 for e in late),
      "the wheels stay stopped after the e-stop")
check(any(e["event"] == "status" and e["estop"] for e in fleet), "a status with estop true")
s = [e for e in log if e["event"] == "summary"][-1]
check(s["fleet"]["commands"] == 4 and s["fleet"]["refused"] == 3, f"fleet counters {s['fleet']}")
check(s["fleet"]["bridges"]["fake"]["injected"] == 4, f"plugin counters {s['fleet']}")
print("seek ok:", len(fleet), "fleet events,", len(odom), "odom")
PY

# --- 2. teleop: twists drive, stop on expiry, nothing after an e-stop ----------------------
config "$tmp/teleop.json" 'c["behaviour"] = {"kind": "teleop", "teleop": {"twist_valid_s": 0.5}}'
{
  for t in 0.5 0.8 1.1 1.4 1.7; do
    echo "{\"after_s\": $t, \"command\": \"twist\", \"v_m_s\": 0.2, \"omega_rad_s\": 0}"
  done
  echo '{"after_s": 3.0, "command": "estop", "engage": true}'
  echo '{"after_s": 3.3, "command": "twist", "v_m_s": 0.2, "omega_rad_s": 0}'
} > "$tmp/teleop.cmd"
ARGONAUT_FAKE_FLEET_EVENTS=$tmp/teleop.events ARGONAUT_FAKE_FLEET_COMMANDS=$tmp/teleop.cmd \
  "$bin" robot -c "$tmp/teleop.json" --json --no-stdin --seconds 4.5 > "$tmp/teleop.out" ||
  fail "teleop run: exit $?"
python3 - "$tmp/teleop.out" "$tmp/teleop.events" <<'PY' || fail "teleop run (above)"
import json, sys
log = [json.loads(l) for l in open(sys.argv[1])]
fleet = [json.loads(l) for l in open(sys.argv[2])]
def check(ok, what):
    if not ok:
        print("FAIL:", what); sys.exit(1)
odom = [e for e in fleet if e["event"] == "odom"]
est = [e for e in log if e["event"] == "estop" and e["node"] == "motion"]
check(len(est) == 1, "one e-stop")
t_e = est[0]["t_s"]
before = [e for e in odom if e["t_s"] < t_e]
x_max = max(e["x_m"] for e in before)
go = [e["t_s"] for e in log if e["event"] == "go"]
stop = [e["t_s"] for e in log if e["event"] == "stop" and e["reason"] == "idle" and go and e["t_s"] > go[0]]
check(len(go) == 1 and stop, f"one go (the first twist) and an idle stop after it: {go} {stop}")
span = stop[0] - go[0]
# The twists span 1.2 s and the last holds 0.5 s: 1.7 s of driving from the first one's arrival
# (the "go"). A twist that reaches the loop late moves that by its lateness: the last one's
# makes it longer, the first one's shorter. The bounds hold while the first is held up at most
# 0.3 s and the last at most 0.6 s; a lone twist, never renewed, would stop after 0.5 s.
check(1.4 <= span <= 2.3, f"the wheels stopped (idle) 1.7 s after the first twist ({span:.2f} s)")
# 0.2 m/s for that span, less the motor's acceleration ramp at the start (a few mm).
check(abs(x_max - 0.2 * span) <= 0.03, f"teleop drove 0.2 m/s x {span:.2f} s forward (x {x_max:.3f})")
check(all(abs(e["y_m"]) < 0.01 and abs(e["yaw_rad"]) < 0.02 for e in odom), "straight ahead")
after = [e for e in odom if e["t_s"] > t_e]
check(after and max(e["x_m"] for e in after) - x_max < 0.005, "no motion after the e-stop")
check(not any(e["event"] == "refused" for e in log), "no twist refused in teleop")
s = [e for e in log if e["event"] == "summary"][-1]
check(s["fleet"]["twists"] == 6, f"six twists taken: {s['fleet']}")
print(f"teleop ok: x {x_max:.3f} m")
PY
echo "robot_fleet_test: PASS"
