#!/usr/bin/env bash
# MQTT: telemetry across a SIGKILL and restart of the broker (issue 11's target: 10 000
# messages, none lost; figures in docs/FLEET.md "MQTT" and docs/PERFORMANCE.md).
#   bash tools/bench-mqtt.sh [build-dir] [messages] [rate-hz]   (build/release, 10000, 2000)
# Runs the restart part of tests/fleet/mqtt_broker_test.py: its own mosquitto on 127.0.0.1 and a
# free port (persistence on, autosave_interval 1), two persistent QoS 1 subscribers (one stays
# and reconnects, one is away and collects afterwards), `argonaut fleet --replay` of `messages`
# events at `rate-hz`; the broker is SIGKILLed once a fifth has arrived and restarted a second
# later on the same port and persistence. Then the same with the bridge's resend window off
# (resend_window_s 0), which shows what the window is for: a killed broker loses what it
# acknowledged since its last save. Not a unit test: times depend on the machine's load.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
messages=${2:-10000}
rate=${3:-2000}
cmake --build "$build" -j2 --target argonaut argonaut_fleet >/dev/null
argonaut="$PWD/$build/tools/argonaut/argonaut"
summary() {
  python3 - "$1" <<'PY'
import json, sys
lines = [l for l in open(sys.argv[1]) if l.startswith("{")]
f = json.loads(lines[-1])
m = f["bridge"]
print("  %d messages at %g/s; broker killed at %.2f s (%d delivered), up again at %.2f s; "
      "argonaut fleet done at %.2f s" % (f["messages"], f["rate_hz"], f["kill_s"],
                                         f["seen_at_kill"], f["restart_s"], f["fleet_done_s"]))
print("  bridge: published %d, acked %d, resent %d, dropped %d, reconnects %d, unacked at close %d"
      % (m["published"], m["acked"], m["resent"], m["dropped"], m["reconnects"],
         m["unacked_at_close"]))
for k in ("live", "late"):
    s = f[k]
    print("  %s subscriber: %d received, %d unique, lost %d, duplicates %d"
          % (k, s["received"], s["unique"], s["lost"], s["duplicates"]))
print("  all %d at the live subscriber %.2f s after the start: %.0f messages/s end to end"
      % (f["messages"], f["live_complete_s"], f["messages"] / f["live_complete_s"]))
PY
}
echo "bench-mqtt: resend window on (the bridge's default, 5 s)"
set +e
python3 tests/fleet/mqtt_broker_test.py --argonaut "$argonaut" --messages "$messages" \
  --rate "$rate" --only restart --json > /tmp/bench-mqtt.$$ 2>&1
rc=$?
set -e
grep -E '^(FAIL|kept)' /tmp/bench-mqtt.$$ || true
summary /tmp/bench-mqtt.$$
echo "bench-mqtt: resend window off (resend_window_s 0; losses expected, not a failure)"
python3 tests/fleet/mqtt_broker_test.py --argonaut "$argonaut" --messages "$messages" \
  --rate "$rate" --only restart --json --resend-window 0 > /tmp/bench-mqtt.$$ 2>&1 || true
grep -E '^(FAIL)' /tmp/bench-mqtt.$$ || true
summary /tmp/bench-mqtt.$$
rm -f /tmp/bench-mqtt.$$
exit $rc
