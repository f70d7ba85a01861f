#!/usr/bin/env bash
# `argonaut bus send / echo / nodes / --monitor --json` end to end over loopback TCP links
# (issue 11, "The CLI that users expect"):
#  1. TCP links: a listening node and a connecting node find each other whichever starts first
#     (the connecting side backs off and retries); a link that is down says why.
#  2. send -> echo: text and hex payloads arrive as JSON lines (source, subject, payload_hex,
#     payload_text); two sends in a row from the same address are both delivered (each send is a
#     new boot: restart detection); --reliable --to is acknowledged; to nobody it exits 1.
#  3. nodes: the peer is listed alive with the link it was heard on.
#  4. --monitor --json: one counters object a second, filters, the reason of a down link.
#  5. Bad configs (tcp and telemetry keys) exit 2 naming the key; bad options exit 2; a token
#     required on loopback runs.
#  6. --estop / --reset from `bus send` stop and release a running `argonaut robot` (TCP bus).
# Usage: bus_cli_test.sh ARGONAUT SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "bus_cli_test: FAIL: $*"; exit 1; }
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
wait_for() {  # file pattern (a loaded machine: up to 30 s)
  for _ in $(seq 300); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  fail "timed out waiting for '$2' in $1: $(cat "$1" 2>/dev/null)"
}
expect_rc() {  # rc message-part command...
  local want=$1 part=$2
  shift 2
  set +e
  out=$("$@" 2>&1)
  rc=$?
  set -e
  [ "$rc" -eq "$want" ] || fail "expected exit $want from [$*], got $rc: $out"
  [[ "$out" == *"$part"* ]] || fail "expected '$part' from [$*], got: $out"
}

port=$(free_port)
cat > "$tmp/a.json" <<EOF
{"role": "node", "address": "2", "links": [{"tcp": "127.0.0.1:$port", "mode": "listen"}]}
EOF
cat > "$tmp/b.json" <<EOF
{"role": "node", "address": "3",
 "links": [{"tcp": "127.0.0.1:$port", "mode": "connect", "reconnect_max_ms": 50}]}
EOF

# --- 1 + 4. a connecting node with nobody listening: down, and why --------------------------
"$bin" bus -c "$tmp/b.json" --monitor --json --duration 1.5 > "$tmp/down.jsonl" ||
  fail "monitor exit $?"
python3 - "$tmp/down.jsonl" <<'PY' || fail "monitor of a down link: $(cat "$tmp/down.jsonl")"
import json, sys
objs = [json.loads(l) for l in open(sys.argv[1])]
c = [o for o in objs if "links" in o]
assert c, objs
l = c[-1]["links"][0]
assert l["state"] == "down" and l["reason"] == "Connection refused", l
for k in ("frames_tx", "crc_errors", "version_errors", "tx_dropped", "disconnects", "reconnects"):
    assert k in l, k
for k in ("published", "delivered", "duplicates", "restarts", "sources_full", "stale_acks"):
    assert k in c[-1]["node"], k
PY

# --- 2. send -> echo ----------------------------------------------------------------------
"$bin" bus echo -c "$tmp/b.json" --json --count 4 --duration 30 > "$tmp/echo.jsonl" &
epid=$!
pids+=($epid)
sleep 0.3  # echo starts first: its connects are refused and back off until a sender listens
"$bin" bus send -c "$tmp/a.json" --subject 0x0100 --payload hello > "$tmp/send1.txt" ||
  fail "send 1: $(cat "$tmp/send1.txt")"
grep -q "sent message subject 256 (5 bytes) from 2" "$tmp/send1.txt" || fail "send 1 said: $(cat "$tmp/send1.txt")"
"$bin" bus send -c "$tmp/a.json" --subject 0x0100 --payload hello > /dev/null || fail "send 2 (same text)"
"$bin" bus send -c "$tmp/a.json" --subject 7 --hex 00ff10 --json > "$tmp/send3.json" || fail "send 3"
grep -q '"sent":true' "$tmp/send3.json" || fail "send 3 said: $(cat "$tmp/send3.json")"
"$bin" bus send -c "$tmp/a.json" --subject 9 --payload acked --to 3 --reliable > "$tmp/send4.txt" ||
  fail "reliable send: $(cat "$tmp/send4.txt")"
grep -q "acknowledged" "$tmp/send4.txt" || fail "reliable send not acknowledged: $(cat "$tmp/send4.txt")"
wait "$epid" || fail "echo exit $?"
python3 - "$tmp/echo.jsonl" <<'PY' || fail "echo output: $(cat "$tmp/echo.jsonl")"
import json, sys
ev = [json.loads(l) for l in open(sys.argv[1])]
assert len(ev) == 4, ev
assert [e["subject"] for e in ev] == [256, 256, 7, 9], ev
assert all(e["source"] == "2" for e in ev), ev
assert ev[0]["payload_text"] == "hello" and ev[0]["payload_hex"] == "68656c6c6f", ev[0]
assert ev[1]["payload_text"] == "hello", ev[1]  # a second send of the same text: not a duplicate
assert ev[2]["payload_hex"] == "00ff10" and "payload_text" not in ev[2], ev[2]
assert ev[3]["payload_text"] == "acked", ev[3]
assert all(isinstance(e["time"], float) and e["link"] == "link0" for e in ev), ev
PY
# --subject filter: only subject 5 is printed
"$bin" bus echo -c "$tmp/b.json" --subject 5 --count 1 --duration 30 > "$tmp/echo5.txt" &
epid=$!
pids+=($epid)
sleep 0.3
"$bin" bus send -c "$tmp/a.json" --subject 4 --payload four > /dev/null || fail "send subject 4"
"$bin" bus send -c "$tmp/a.json" --subject 5 --payload five > /dev/null || fail "send subject 5"
wait "$epid" || fail "echo --subject exit $?"
[ "$(cat "$tmp/echo5.txt")" = "2 subject 5 seq 0: five" ] || fail "echo --subject 5 printed: $(cat "$tmp/echo5.txt")"
# reliable to an address nobody has: exit 1 (the link is up, no ack comes)
"$bin" bus echo -c "$tmp/b.json" --duration 6 > /dev/null &
epid=$!
pids+=($epid)
expect_rc 1 "did not acknowledge" "$bin" bus send -c "$tmp/a.json" --subject 9 --payload x --to 9 --reliable
# no peer at all: exit 1 with the reason
expect_rc 1 "no link came up" "$bin" bus send -c "$tmp/b.json" --subject 9 --payload x --wait 0.3
kill "$epid" 2>/dev/null || true

# --- 3. nodes ------------------------------------------------------------------------------
"$bin" bus -c "$tmp/a.json" --duration 8 > /dev/null &
apid=$!
pids+=($apid)
"$bin" bus nodes -c "$tmp/b.json" --wait 1.5 --json > "$tmp/nodes.json" || fail "nodes exit $?"
python3 - "$tmp/nodes.json" <<'PY' || fail "nodes: $(cat "$tmp/nodes.json")"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["self"]["address"] == "3", j
assert j["links"][0]["state"] == "up", j
p = [x for x in j["peers"] if x["address"] == "2"]
assert p and p[0]["alive"] and p[0]["via"] == "link0" and p[0]["heartbeats"] >= 3, j
assert p[0]["boot_id"] > 0, p
PY
"$bin" bus nodes -c "$tmp/b.json" --wait 0.5 > "$tmp/nodes.txt" || fail "nodes (text) exit $?"
grep -q "^peer 2 alive via link0" "$tmp/nodes.txt" || fail "nodes text: $(cat "$tmp/nodes.txt")"
# --monitor --json --source filter: frames from 2 only (heartbeats are frames of kind 3)
"$bin" bus -c "$tmp/b.json" --monitor --json --source 2 --duration 1.2 > "$tmp/mon.jsonl" || fail "monitor"
python3 - "$tmp/mon.jsonl" <<'PY' || fail "monitor --source: $(head -c 2000 "$tmp/mon.jsonl")"
import json, sys
objs = [json.loads(l) for l in open(sys.argv[1])]
frames = [o for o in objs if "kind" in o]
assert frames and all(o["source"] == "2" for o in frames), objs[:5]
assert any("links" in o and o["links"][0]["state"] == "up" for o in objs), objs[-1]
PY
kill "$apid" 2>/dev/null || true
wait "$apid" 2>/dev/null || true

# --- 5. config and option errors ------------------------------------------------------------
cfg() { echo "$1" > "$tmp/bad.json"; }
cfg '{"role": "node", "address": "2", "links": [{"tcp": "localhost"}]}'
expect_rc 2 'links[0].tcp: must be "host:port"' "$bin" bus -c "$tmp/bad.json"
cfg '{"role": "node", "address": "2", "links": [{"tcp": "127.0.0.1:70000"}]}'
expect_rc 2 'links[0].tcp: must be "host:port" with port 1..65535' "$bin" bus -c "$tmp/bad.json"
cfg '{"role": "node", "address": "2", "links": [{"tcp": "127.0.0.1:7000", "mode": "accept"}]}'
expect_rc 2 'links[0].mode: must be "connect" or "listen"' "$bin" bus -c "$tmp/bad.json"
cfg '{"role": "node", "address": "2", "links": [{"tcp": "127.0.0.1:7000", "baud": 9600}]}'
expect_rc 2 'links[0].baud' "$bin" bus -c "$tmp/bad.json"
cfg '{"role": "node", "address": "2", "links": [{"tcp": "127.0.0.1:7000", "path": "/dev/null"}]}'
expect_rc 2 'exactly one of "path"' "$bin" bus -c "$tmp/bad.json"
cfg '{"role": "node", "address": "2", "links": [{"tcp": "127.0.0.1:7000", "reconnect_max_ms": 0}]}'
expect_rc 2 'links[0].reconnect_max_ms: must be an integer in 1..60000' "$bin" bus -c "$tmp/bad.json"
expect_rc 2 "--subject is required" "$bin" bus send -c "$tmp/a.json" --payload x
expect_rc 2 "--reliable needs --to" "$bin" bus send -c "$tmp/a.json" --subject 1 --payload x --reliable
expect_rc 2 "not 0..65535" "$bin" bus send -c "$tmp/a.json" --subject 65536 --payload x
expect_rc 2 "hex digits" "$bin" bus send -c "$tmp/a.json" --subject 1 --hex abc
expect_rc 2 "excludes" "$bin" bus send -c "$tmp/a.json" --estop --reset
expect_rc 2 "go with --monitor" "$bin" bus -c "$tmp/a.json" --json
expect_rc 2 "--config is required" "$bin" bus
cfg '{"role": "node", "address": "2", "telemetry_port": 0, "telemetry_bind": "0.0.0.0", "links": []}'
expect_rc 2 'telemetry_token: is required when telemetry_bind is not a loopback address' "$bin" bus -c "$tmp/bad.json"
cfg '{"role": "node", "address": "2", "telemetry_port": 0, "telemetry_require_token": true, "links": []}'
expect_rc 2 'telemetry_token: is required' "$bin" bus -c "$tmp/bad.json"
cfg '{"role": "node", "address": "2", "telemetry_port": 0, "telemetry_token": "short", "links": []}'
expect_rc 2 'telemetry_token: must be at least 16 characters' "$bin" bus -c "$tmp/bad.json"
cfg '{"role": "node", "address": "2", "telemetry_port": 0, "telemetry_bind": "localhost", "links": []}'
expect_rc 2 'telemetry_bind: ' "$bin" bus -c "$tmp/bad.json"
cfg '{"role": "node", "address": "2", "telemetry_token": "0123456789abcdef", "links": []}'
expect_rc 2 'telemetry_port: is required with' "$bin" bus -c "$tmp/bad.json"
# a token required on loopback (the remote path, tested on 127.0.0.1): the server says so and
# counts auth_failed (clients with a wrong token or none: Telemetry.TokenRequired... in
# sensornet_star_test)
cfg '{"role": "node", "address": "2", "telemetry_port": 0, "telemetry_require_token": true,
      "telemetry_token": "0123456789abcdef", "links": []}'
"$bin" bus -c "$tmp/bad.json" --monitor --duration 1.2 > "$tmp/tele.txt" || fail "token telemetry exit $?"
grep -q "^telemetry on 127.0.0.1:[0-9]* (token required)" "$tmp/tele.txt" || fail "telemetry: $(cat "$tmp/tele.txt")"
grep -q "auth_failed 0" "$tmp/tele.txt" || fail "no auth_failed counter: $(cat "$tmp/tele.txt")"
cfg '{"role": "bridge", "a": "/dev/null", "b": "/dev/null"}'
expect_rc 2 "need a node config" "$bin" bus echo -c "$tmp/bad.json"

# --- 7. RS-485 master polling over a socat pty pair: the master's broadcast reaches the polled
# station, and the station's reliable send (it may talk only when polled) is acknowledged
command -v socat >/dev/null || fail "socat is required (tools/install-deps.sh)"
socat pty,raw,echo=0,link="$tmp/p0" pty,raw,echo=0,link="$tmp/p1" &
pids+=($!)
for _ in $(seq 100); do [ -e "$tmp/p0" ] && [ -e "$tmp/p1" ] && break; sleep 0.05; done
cat > "$tmp/m485.json" <<EOF
{"role": "node", "address": "2",
 "links": [{"path": "$tmp/p0", "rs485_poll": {"master": true, "stations": ["3"]}}]}
EOF
cat > "$tmp/s485.json" <<EOF
{"role": "node", "address": "3", "links": [{"path": "$tmp/p1", "rs485_poll": {}}]}
EOF
"$bin" bus echo -c "$tmp/s485.json" --json --count 1 --duration 30 > "$tmp/e485.jsonl" 2> "$tmp/e485.err" &
epid=$!
pids+=($epid)
wait_for "$tmp/e485.err" "argonaut bus echo: ready"  # its port is open: no fixed sleep
"$bin" bus send -c "$tmp/m485.json" --subject 12 --payload polled > /dev/null || fail "rs485 master send"
wait "$epid" || fail "rs485 echo exit $?"
grep -q '"payload_text":"polled"' "$tmp/e485.jsonl" || fail "rs485: $(cat "$tmp/e485.jsonl")"
"$bin" bus echo -c "$tmp/m485.json" --json --count 1 --duration 30 > "$tmp/e485m.jsonl" 2> "$tmp/e485m.err" &
epid=$!
pids+=($epid)
wait_for "$tmp/e485m.err" "argonaut bus echo: ready"
"$bin" bus send -c "$tmp/s485.json" --subject 13 --payload answer --to 2 --reliable > "$tmp/s485.txt" ||
  fail "rs485 station send: $(cat "$tmp/s485.txt")"
wait "$epid" || fail "rs485 master echo exit $?"
grep '"source":"3"' "$tmp/e485m.jsonl" | grep -q '"payload_text":"answer"' || fail "rs485 station: $(cat "$tmp/e485m.jsonl")"
cat > "$tmp/bad.json" <<EOF
{"role": "node", "address": "2", "links": [{"path": "$tmp/p0", "rs485_poll": {"master": true}}]}
EOF
expect_rc 2 'links[0].rs485_poll.stations: a master needs' "$bin" bus -c "$tmp/bad.json"
cat > "$tmp/bad.json" <<EOF
{"role": "node", "address": "2",
 "links": [{"path": "$tmp/p0", "rs485_poll": {"master": true, "stations": ["2"]}}]}
EOF
expect_rc 2 'links[0].rs485_poll.stations[0]: must be another' "$bin" bus -c "$tmp/bad.json"
cfg '{"role": "node", "address": "2", "links": [{"can": "nosuchcan0"}]}'
expect_rc 1 'link0: ' "$bin" bus -c "$tmp/bad.json" --duration 0.5

# --- 8. Modbus RTU: a modbus_slave serving a register map file, `bus modbus` as the master
socat pty,raw,echo=0,link="$tmp/m0" pty,raw,echo=0,link="$tmp/m1" &
pids+=($!)
for _ in $(seq 100); do [ -e "$tmp/m0" ] && [ -e "$tmp/m1" ] && break; sleep 0.05; done
echo '{"holding": [1, 2, 3, 4], "input": [100, 200]}' > "$tmp/map.json"
cat > "$tmp/slave.json" <<EOF
{"role": "modbus_slave", "path": "$tmp/m0", "baud": 19200, "unit": 5, "registers": "map.json"}
EOF
cat > "$tmp/master.json" <<EOF
{"role": "modbus_master", "path": "$tmp/m1", "baud": 19200, "response_timeout_ms": 300}
EOF
"$bin" bus -c "$tmp/slave.json" --monitor --json --duration 20 > "$tmp/slave.jsonl" &
spid=$!
pids+=($spid)
sleep 0.3
mb() { "$bin" bus modbus -c "$tmp/master.json" --unit 5 "$@"; }
[ "$(mb --read-holding 0 --count 4)" = '{"address":0,"registers":[1,2,3,4],"unit":5}' ] || fail "modbus read holding: $(mb --read-holding 0 --count 4 2>&1)"
mb --write 1=42,43 > /dev/null || fail "modbus write"
[ "$(mb --read-holding 1 --count 2)" = '{"address":1,"registers":[42,43],"unit":5}' ] || fail "modbus read after write"
[ "$(mb --read-input 1)" = '{"address":1,"registers":[200],"unit":5}' ] || fail "modbus read input"
expect_rc 1 "unit 5: " mb --read-holding 3 --count 2   # past the map: an exception reply
expect_rc 1 "unit 6: " "$bin" bus modbus -c "$tmp/master.json" --unit 6 --read-holding 0   # nobody: timeout
expect_rc 2 "give --read-holding" mb
expect_rc 2 "is not 0..65535" mb --write 1=70000
expect_rc 2 "goes with a modbus_master" "$bin" bus -c "$tmp/master.json"
sleep 1.2  # the monitor prints its counters once a second
kill "$spid" 2>/dev/null || true
wait "$spid" 2>/dev/null || true
grep -q '"write":1' "$tmp/slave.jsonl" || fail "the slave's monitor shows no write: $(cat "$tmp/slave.jsonl")"
grep -q '"modbus_slave":{' "$tmp/slave.jsonl" || fail "no slave counters: $(cat "$tmp/slave.jsonl")"
echo '{"holding": [1, -2]}' > "$tmp/map.json"
expect_rc 2 "holding[1]: must be an integer in 0..65535" "$bin" bus -c "$tmp/slave.json" --duration 0.5
echo '{"holding": [1], "coils": [1]}' > "$tmp/map.json"
expect_rc 2 "coils" "$bin" bus -c "$tmp/slave.json" --duration 0.5

# --- 6. e-stop from `bus send` into a running robot (motion node listens on TCP) -------------
rport=$(free_port)
python3 - "$src/tools/examples/robot-motion.json" "$tmp/robot.json" "$rport" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c["buses"] = [{"name": "link", "kind": "tcp", "host": "127.0.0.1", "port": int(sys.argv[3]), "listen": True}]
c["nodes"].pop("central", None)
json.dump(c, open(sys.argv[2], "w"))
PY
cat > "$tmp/op.json" <<EOF
{"role": "node", "address": "7",
 "links": [{"tcp": "127.0.0.1:$rport", "mode": "connect", "reconnect_max_ms": 50}]}
EOF
"$bin" robot -c "$tmp/robot.json" --json --no-stdin --seconds 12 > "$tmp/robot.jsonl" 2>&1 &
rpid=$!
pids+=($rpid)
# the robot's listener waits for its first peer before it runs: the first send connects it
"$bin" bus send -c "$tmp/op.json" --estop --wait 20 > "$tmp/estop.txt" || fail "send --estop: $(cat "$tmp/estop.txt")"
grep -q "sent e-stop subject 769" "$tmp/estop.txt" || fail "send --estop said: $(cat "$tmp/estop.txt")"
# the first send may land before the motion node has started (its listener waits for a first
# peer before the nodes start): send again until the robot reports it
for _ in $(seq 20); do
  grep -q '"event":"estop"' "$tmp/robot.jsonl" && break
  sleep 0.3
  "$bin" bus send -c "$tmp/op.json" --estop > /dev/null || fail "--estop again"
done
wait_for "$tmp/robot.jsonl" '"event":"estop"'
sleep 0.3
"$bin" bus send -c "$tmp/op.json" --reset > /dev/null || fail "send --reset"
wait_for "$tmp/robot.jsonl" '"event":"reset"'
kill -TERM "$rpid"
wait "$rpid" || fail "robot exit $?: $(tail -5 "$tmp/robot.jsonl")"
python3 - "$tmp/robot.jsonl" <<'PY' || fail "robot e-stop events: $(grep -E 'estop|reset' "$tmp/robot.jsonl")"
import json, sys
ev = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
kinds = [(e.get("event"), e.get("reason")) for e in ev]
i = kinds.index(("estop", "operator"))
assert ev[i]["source"] == "7", ev[i]
assert ("stop", "estop") in kinds[i:], kinds
j = kinds.index(("reset", "operator"))
assert j > i, kinds
PY
echo "bus_cli_test: ok"
