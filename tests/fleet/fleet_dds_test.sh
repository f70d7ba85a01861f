#!/usr/bin/env bash
# The DDS bridge between processes (docs/FLEET.md, "DDS", "What was tested"): two `argonaut
# fleet` bridges (r1: cmd_vel subscribe, listening to the bearings of /r1 and /r2; r2: cmd_vel
# publish) and fleet_dds_peer, a Cyclone DDS program on the same IDL standing in for ROS 2 nodes,
# on a loopback-only domain of their own. Checks: every published event arrives with its fields;
# commands arrive (and a goal in another frame is refused); a bridge ignores its own samples;
# cmd_vel goes one way only; no socket of the three processes binds another address than
# 127.0.0.1; a malformed cyclone_config is a clear error with exit 1.
#   fleet_dds_test.sh ARGONAUT FLEET_DDS_PEER OUTDIR LOOPBACK_BIND_SO
set -euo pipefail
argonaut=$(realpath "${1:?argonaut}") peer=$(realpath "${2:?fleet_dds_peer}") out=$(realpath -m "${3:?outdir}")
shim=$(realpath "${4:?libfleet_loopback_bind.so}")
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$out" && mkdir -p "$out" && cd "$out"
domain=212  # this test's own domain (fleet_dds_cdr_test: 211)
bash "$here/dds_loopback_config.sh" 3 > cyclone.xml
uri="file://$out/cyclone.xml"
fail() { echo "FAIL: $*" >&2; exit 1; }

fleet_json() {  # name namespace cmd_vel peers-json
  cat <<EOF
{"robot": {"name": "$1"}, "fleet": {"dds": {"domain_id": $domain, "namespace": "$2",
  "cmd_vel": "$3", "peers": $4, "cyclone_config": "$uri"}}}
EOF
}
fleet_json r1 /r1 subscribe '["/r1", "/r2"]' > r1.json
fleet_json r2 r2 publish '[]' > r2.json

# r1's events from t = 3 s (after discovery), alive until t = 6.5 s.
cat > r1.jsonl <<'EOF'
{"event":"note","t_s":0}
{"event":"bearing","t_s":3.0,"azimuth_deg":90,"confidence":0.75,"track":7}
{"event":"odom","t_s":3.0,"x_m":1.5,"y_m":-2.0,"yaw_rad":0.5,"v_m_s":0.25,"omega_rad_s":-0.5}
{"event":"heard","t_s":3.1,"from":2,"to":1,"text":"hi r1","ok":true,"for_us":true,"snr_db":12.5,"start_s":1.25,"end_s":2.0}
{"event":"path","t_s":3.1,"poses":[[0,0,0],[1.0,1.0,1.5]]}
{"event":"status","t_s":3.2,"phase":"seek","reason":"goal","stopped":false,"estop":false}
{"event":"twist","t_s":3.2,"v_m_s":0.3,"omega_rad_s":0.1}
{"event":"bearing","t_s":3.3,"azimuth_deg":-170,"confidence":0.5,"track":8}
{"event":"bearing","t_s":3.4,"azimuth_deg":270,"confidence":0.25,"track":9}
{"event":"note","t_s":6.5}
EOF
{
  echo '{"event":"note","t_s":0}'
  for i in 0 1 2 3 4; do
    echo "{\"event\":\"bearing\",\"t_s\":3.$((i)),\"azimuth_deg\":$((10 * i)),\"confidence\":0.5,\"track\":$i}"
  done
  echo '{"event":"twist","t_s":3.1,"v_m_s":0.4,"omega_rad_s":-0.2}'
  echo '{"event":"twist","t_s":3.2,"v_m_s":0.4,"omega_rad_s":-0.2}'
  echo '{"event":"note","t_s":6.5}'
} > r2.jsonl

# Every process of the test binds loopback only (loopback_bind.c says why).
export LD_PRELOAD=$shim
"$peer" --config "$uri" --domain $domain --seconds 7 --listen /r1 --listen /r2 \
  --commands /r1 --commands /r2 > peer.out 2> peer.err &
peer_pid=$!
"$argonaut" fleet -c r1.json --replay r1.jsonl > r1.out 2> r1.err &
r1_pid=$!
"$argonaut" fleet -c r2.json --replay r2.jsonl > r2.out 2> r2.err &
r2_pid=$!

# The network rule: every inet socket of the three processes is bound to 127.0.0.1.
sleep 2
echo "pids: peer $peer_pid r1 $r1_pid r2 $r2_pid" > pids.txt
python3 - "$peer_pid" "$r1_pid" "$r2_pid" <<'EOF' > sockets.txt || { cat sockets.txt; fail "a socket binds another address"; }
import os, sys
tables = {}
for proto in ("udp", "udp6", "tcp", "tcp6", "raw", "raw6"):
    try:
        lines = open("/proc/net/" + proto).read().splitlines()[1:]
    except FileNotFoundError:
        continue
    for l in lines:
        f = l.split()
        tables[f[9]] = (proto, f[1])
bad = 0
for pid in sys.argv[1:]:
    inet = 0
    if not os.path.isdir(f"/proc/{pid}/fd"):
        print(pid, "is not running")
        bad += 1
        continue
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if not target.startswith("socket:["):
            continue
        inode = target[8:-1]
        if inode not in tables:
            continue  # a unix socket
        proto, local = tables[inode]
        addr = local.split(":")[0]
        inet += 1
        ok = addr in ("0100007F", "00000000000000000000000001000000",
                      "0000000000000000FFFF00000100007F")
        print(pid, proto, local, "ok" if ok else "NOT LOOPBACK")
        bad += not ok
    if inet == 0:
        print(pid, "has no inet socket (is it running?)")
        bad += 1
sys.exit(1 if bad else 0)
EOF
wait $r1_pid || fail "r1 exited $? ($(cat r1.err))"
wait $r2_pid || fail "r2 exited $? ($(cat r2.err))"
wait $peer_pid || fail "peer exited $? ($(cat peer.err))"

python3 - <<'EOF' || fail "see the lines above"
import json, math
def lines(f):
    return [json.loads(l) for l in open(f) if l.strip()]
peer, r1, r2 = lines("peer.out"), lines("r1.out"), lines("r2.out")
errors = []
def check(cond, what):
    if not cond:
        errors.append(what)
def on(topic):
    return [m for m in peer if m.get("topic") == topic and m["type"] != "cdr"]
def near(a, b, tol=1e-12):
    return abs(a - b) <= tol

# Events of r1, as a ROS 2 node sees them.
odom = on("rt/r1/odom")
check(len(odom) == 1, f"rt/r1/odom: {len(odom)} samples, want 1")
if odom:
    o = odom[0]
    check(o["header"]["frame_id"] == "odom" and o["child_frame_id"] == "base_link", "odom frames")
    p = o["pose"]
    check(near(p["x"], 1.5) and near(p["y"], -2.0) and near(p["qz"], math.sin(0.25))
          and near(p["qw"], math.cos(0.25)), f"odom pose {p}")
    check(o["pose_covariance_diagonal"] == [1e-3, 1e-3, 1e6, 1e6, 1e6, 1e-2], "pose covariance")
    check(near(o["linear_x"], 0.25) and near(o["angular_z"], -0.5), "odom twist")
    check(o["header"]["stamp_ns"] > 1.6e18, "odom stamp is the system clock")
bearings = on("rt/r1/bearing")
check([b["track"] for b in bearings] == [7, 8, 9], f"rt/r1/bearing tracks {bearings}")
if len(bearings) == 3:
    check(all(b["robot"] == "r1" and b["header"]["frame_id"] == "base_link" for b in bearings),
          "bearing robot and frame")
    check([round(b["azimuth_rad"], 12) for b in bearings]
          == [round(math.pi / 2, 12), round(-170 * math.pi / 180, 12), round(-math.pi / 2, 12)],
          "bearing azimuths in radians, (-pi, pi]")
    check(near(bearings[0]["confidence"], 0.75), "bearing confidence")
heard = on("rt/r1/heard")
check(len(heard) == 1 and heard[0]["text"] == "hi r1" and heard[0]["from_address"] == 2
      and heard[0]["to_address"] == 1 and heard[0]["for_us"] and near(heard[0]["snr_db"], 12.5)
      and near(heard[0]["end_s"], 2.0), f"rt/r1/heard {heard}")
path = on("rt/r1/path")
check(len(path) == 1 and len(path[0]["poses"]) == 2 and near(path[0]["poses"][1]["x"], 1.0)
      and near(path[0]["poses"][1]["qz"], math.sin(0.75))
      and path[0]["poses"][1]["frame_id"] == "odom", f"rt/r1/path {path}")
status = on("rt/r1/status")
check(len(status) == 1 and status[0]["phase"] == "seek" and status[0]["reason"] == "goal"
      and status[0]["stopped"] is False, f"rt/r1/status {status}")
# The bytes on the wire: CDR_LE encapsulation (XCDR1), then the Bearing in .msg order.
raw = [bytes.fromhex(m["hex"]) for m in peer if m.get("type") == "cdr" and m["topic"] == "rt/r1/bearing"]
check(len(raw) == 3, f"rt/r1/bearing serialized: {len(raw)} samples")
if raw:
    import struct
    want = (struct.pack("<I", 10) + b"base_link\0" + b"\0\0" + struct.pack("<I", 3) + b"r1\0"
            + b"\0" + struct.pack("<ddi", math.pi / 2, 0.75, 7))
    check(raw[0][:4] == b"\x00\x01\x00\x00", f"encapsulation {raw[0][:4].hex()}, want 00010000")
    check(raw[0][12:] == want, f"bearing bytes {raw[0][12:].hex()}, want {want.hex()}")
# cmd_vel one way: r1 (subscribe) never publishes it, r2 (publish) does.
check(on("rt/r1/cmd_vel") == [], "r1 is in cmd_vel subscribe mode but published cmd_vel")
tw = on("rt/r2/cmd_vel")
check(len(tw) == 2 and all(near(t["linear_x"], 0.4) and near(t["angular_z"], -0.2) for t in tw),
      f"rt/r2/cmd_vel {tw}")

# Commands the peer sent to both.
def commands(out, kind):
    return [c for c in out if c.get("command") == kind]
t1 = commands(r1, "twist")
check(len(t1) == 1 and near(t1[0]["v_m_s"], 0.25) and near(t1[0]["omega_rad_s"], -0.5)
      and t1[0]["via"] == "dds", f"r1 twist commands {t1}")
check(commands(r2, "twist") == [], "r2 is in cmd_vel publish mode but took a twist command")
for name, out in (("r1", r1), ("r2", r2)):
    g = commands(out, "goal")
    check(len(g) == 1 and near(g[0]["x_m"], 1.5) and near(g[0]["y_m"], -2.0)
          and near(g[0]["yaw_rad"], 0.75, 1e-9), f"{name} goals {g} (the map goal is refused)")
    check(commands(out, "estop") == [{"command": "estop", "engage": True, "via": "dds"}],
          f"{name} estop")
    check(commands(out, "say") == [{"command": "say", "to": 3, "text": "hello fleet",
                                    "via": "dds"}], f"{name} say")

# Counters: own samples ignored, peers' counted, refusals said.
s1 = [l for l in r1 if l.get("event") == "summary"][0]["fleet"]["dds"]
s2 = [l for l in r2 if l.get("event") == "summary"][0]["fleet"]["dds"]
check(s1["peer_bearings"] == {"/r1": 0, "/r2": 5}, f"r1 peer bearings {s1['peer_bearings']}")
check(s1["peer_latency"]["count"] == 5 and s1["peer_samples_lost"] == 0, "r1 peer latency")
check(s1["published"]["bearing"] == 3 and s1["published"]["cmd_vel"] == 0
      and s1["not_sent"] == 1, f"r1 published {s1['published']}")
check(s2["published"]["cmd_vel"] == 2 and s2["published"]["bearing"] == 5, "r2 published")
for s in (s1, s2):
    check(s["rejected"] == 1 and "map" in s.get("last_rejected", ""), f"rejected {s}")
    check(s["received"]["goal_pose"] == 1 and s["received"]["estop"] == 1, "received")
    check(s["queue_dropped"] == 0 and s["publish_errors"] == 0, "no drops, no errors")
for e in errors:
    print("FAIL:", e)
if errors:
    raise SystemExit(1)
print("dds processes: all checks passed")
EOF

# A malformed cyclone_config: a clear error naming the key, exit 1, no crash.
cat > bad.json <<EOF
{"robot": {"name": "r1"}, "fleet": {"dds": {"domain_id": $domain,
  "cyclone_config": "<CycloneDDS><Domain><General><Bogus>1</Bogus>"}}}
EOF
rc=0
"$argonaut" fleet -c bad.json --seconds 1 > bad.out 2> bad.err || rc=$?
[ "$rc" -eq 1 ] || fail "malformed cyclone_config: exit $rc, want 1 ($(cat bad.err))"
grep -q "fleet.dds.cyclone_config" bad.err || fail "malformed cyclone_config: $(cat bad.err)"
echo "malformed cyclone_config: exit 1: $(grep fleet.dds bad.err)"
