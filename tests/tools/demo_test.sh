#!/usr/bin/env bash
# argonaut demo end to end (issue 14): exit 0, the five stages printed in order and ok, what each
# robot heard as 4-channel WAV, demo.json agreeing with the printed stages.
#   demo_test.sh ARGONAUT OUT_DIR
set -euo pipefail
argonaut=$1
out=$2
rm -rf "$out"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
fail() { echo "demo_test: $*" >&2; cat "$log" >&2; exit 1; }
code=0
"$argonaut" demo --out-dir "$out" >"$log" 2>&1 || code=$?
[ "$code" -eq 0 ] || fail "exit $code, expected 0"
cat "$log"
n=0
for stage in 1 2 3 4 5; do
  line=$(grep -n "^stage $stage of 5 " "$log" | head -1) || fail "stage $stage not printed"
  [[ $line == *"stage $stage of 5 ok"* ]] || fail "stage $stage not ok: $line"
  at=${line%%:*}
  [ "$at" -gt "$n" ] || fail "stage $stage printed out of order"
  n=$at
done
grep -q "^demo ok: 5 of 5 stages ok" "$log" || fail "no 'demo ok' verdict"
grep -q "A says 'B, come here' to B" "$log" || fail "stage 1 is not A calling B by name"
python3 - "$out" <<'PY'
import json, sys, wave
out = sys.argv[1]
for robot in "AB":
    with wave.open(f"{out}/heard-{robot}.wav") as w:
        assert w.getnchannels() == 4, f"heard-{robot}.wav: {w.getnchannels()} channels"
        assert w.getframerate() == 48000
        assert w.getnframes() > 48000 * 30, f"heard-{robot}.wav: {w.getnframes()} frames"
j = json.load(open(f"{out}/demo.json"))
assert j["ok"] is True
assert [s["name"] for s in j["stages"]] == ["call", "answer", "homing", "arrival", "home"], j["stages"]
assert all(s["ok"] for s in j["stages"])
# B stopped beside A (the stage-3 judge: within 0.4 m of the 0.5 m stop distance)
assert abs(j["final_distance_m"] - j["stop_distance_m"]) <= 0.4, j["final_distance_m"]
# the links: nothing taken from a robot's own speaker, no failure, no duplicate delivered
for robot in "AB":
    c = j["link"][robot]
    assert c["failed"] == 0, (robot, c)
    assert c["self_heard"] > 0, (robot, c)  # each heard itself, and knew it
# A sends one acknowledged message (the call; its homing calls are broadcasts), B two (the
# answer, the arrival): each delivered, and A received both of B's, B the call and the homing calls
assert j["link"]["A"]["delivered"] == 1 and j["link"]["B"]["delivered"] == 2, j["link"]
assert j["link"]["A"]["received"] == 2 and j["link"]["B"]["received"] >= 1, j["link"]
print("demo_test: ok")
PY
