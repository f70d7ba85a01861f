#!/usr/bin/env bash
# Issue 14's live pair: two `argonaut robot` processes (phonemes.link, live audio) share one
# private PulseAudio null sink (tests/support/private_pulse.sh): each plays its frames into the
# sink and records the sink's monitor, so each hears both speakers, its own included. Each sends
# N acknowledged messages to the other ("say N text" on its standard input, all queued at once).
# Checks, for each robot: every message delivered (a "delivered" event each, none failed), every
# message of the other received exactly once (retries acked again, never delivered twice), none
# received from its own address (its own speaker is heard and recognised: self_heard), no
# address conflict.
# A loaded machine can make the device threads miss deadlines (output underflows, input
# overflows) and damage a frame past the link's retries: the exchange is then repeated (up to
# kAttempts, the test mode only); a failure with no xrun reported fails at once.
#   robot_link_test.sh ARGONAUT [N [--bench]]   N messages each way (default 3); --bench prints
#   the figures of one run and never repeats it (tools/bench-robot-link.sh)
# Exit 77 (skipped) only when PulseAudio, pactl or the ALSA pulse plugin is not installed, and
# never with CI=true (exit 1 then).
set -u
argonaut=${1:?usage: robot_link_test.sh ARGONAUT [N [--bench]]}
case $argonaut in /*) ;; *) argonaut=$PWD/$argonaut ;; esac  # the test runs in its own dir
n=${2:-3}
bench=${3:-}
kAttempts=3
[ "$bench" = "--bench" ] && kAttempts=1

skip() {
  [ "${CI:-}" = true ] && { echo "FAIL: $* (CI=true: no skips)"; exit 1; }
  echo "SKIP: $*"; exit 77
}
command -v pulseaudio >/dev/null 2>&1 || skip "pulseaudio is not installed"
command -v pactl >/dev/null 2>&1 || skip "pactl is not installed"
plugin=$(ls /usr/lib/*/alsa-lib/libasound_module_pcm_pulse.so /usr/lib/alsa-lib/libasound_module_pcm_pulse.so 2>/dev/null | head -n1)
[ -n "$plugin" ] || skip "the ALSA pulse plugin (libasound2-plugins) is not installed"
command -v python3 >/dev/null 2>&1 || { echo "FAIL: python3 is not installed"; exit 1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/argonaut_robot_link.XXXXXX")
# shellcheck source=../support/private_pulse.sh
. "$(dirname "$0")/../support/private_pulse.sh"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  exec 7>&- 8>&- 2>/dev/null
  private_pulse_stop "$work"
  rm -rf "$work"
}
trap cleanup EXIT
cd "$work" || exit 1
show_err() { grep -v -i -e '^ALSA lib' -e 'jack' -e '^Cannot connect' "$1" | tail -n 12; }

# Robot k: phoneme address k, a two-microphone array on the sink's mono monitor captured as two
# identical channels (an array needs two microphones; the bearings are then meaningless, so the
# behaviour is idle), hearing and motion nodes on a loopback bus.
for k in 1 2; do
  cat > "r$k.json" <<EOF
{
  "robot": {"name": "R$k", "address": "$k"},
  "array": {"mics": [[0.075, 0, 0], [-0.075, 0, 0]]},
  "audio": {"source": "live", "capture": {"rate_hz": 48000, "channels": 2}},
  "phonemes": {"profile": "default", "address": $k, "link": {}},
  "buses": [{"name": "onboard", "kind": "loopback"}],
  "motor": {"driver": "sim"},
  "nodes": {
    "hearing": {"address": "$k.1", "buses": ["onboard"], "publish_to": "$k.2"},
    "motion": {"address": "$k.2", "buses": ["onboard"], "hearing": "$k.1"}
  },
  "behaviour": {"kind": "idle"}
}
EOF
done

private_pulse_start "$work" > pulse.why || { echo "FAIL: $(cat pulse.why)"; exit 1; }

wait_start() {  # pid log
  for _ in $(seq 600); do
    grep -q '"event":"start"' "$2" && return 0
    kill -0 "$1" 2>/dev/null || return 1
    sleep 0.05
  done
  return 1
}
ended() {  # log: delivered + failed events
  grep -c -e '"event":"delivered"' -e '"event":"failed"' "$1"
}

pair() {  # one exchange; prints ok / xrun / fail with the figures
  rm -f in1 in2 o1 o2 e1 e2
  mkfifo in1 in2
  "$argonaut" robot -c r1.json --json < in1 > o1 2> e1 &
  p1=$!
  "$argonaut" robot -c r2.json --json < in2 > o2 2> e2 &
  p2=$!
  pids=("$p1" "$p2")
  exec 7> in1 8> in2
  if ! wait_start $p1 o1 || ! wait_start $p2 o2; then
    echo "fail: a robot did not start"; show_err e1; show_err e2
    exec 7>&- 8>&-; kill $p1 $p2 2>/dev/null; wait $p1 $p2 2>/dev/null; return
  fi
  sleep 1  # both capturing before the first frame
  local t0=$SECONDS
  for i in $(seq "$n"); do
    echo "say 2 message $i from one" >&7
    echo "say 1 message $i from two" >&8
  done
  # Each message takes about 3.5 s of airtime with its ack; all retries of the last one end
  # within 6 x (1.6 + 2.5 + 4) s of its first attempt.
  local limit=$((t0 + 50 + n * 12))
  while [ $SECONDS -lt $limit ]; do
    [ "$(ended o1)" -ge "$n" ] && [ "$(ended o2)" -ge "$n" ] && break
    kill -0 $p1 2>/dev/null && kill -0 $p2 2>/dev/null || break
    sleep 0.5
  done
  local elapsed=$((SECONDS - t0))
  sleep 3  # the last acks heard and counted
  echo quit >&7; echo quit >&8
  exec 7>&- 8>&-
  wait $p1; local rc1=$?
  wait $p2; local rc2=$?
  pids=()
  # ROBOT_LINK_KEEP=DIR keeps the two robots' logs (o1, o2: JSON lines) for a look
  [ -n "${ROBOT_LINK_KEEP:-}" ] && mkdir -p "$ROBOT_LINK_KEEP" && cp o1 o2 e1 e2 "$ROBOT_LINK_KEEP"/
  python3 - o1 o2 "$n" "$rc1" "$rc2" "$elapsed" <<'PY'
import json, sys
n, rc1, rc2, elapsed = int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
logs = []
for path in sys.argv[1:3]:
    try:
        logs.append([json.loads(l) for l in open(path) if l.strip()])
    except ValueError as e:
        print(f"fail: {path}: not JSON lines ({e})"); sys.exit()
problems, xrun, figures = [], False, []
for me, peer in ((1, 2), (2, 1)):
    log, ev = logs[me - 1], lambda k: [e for e in logs[me - 1] if e.get("event") == k and e.get("node") == "link"]
    said = {e["id"]: e["text"] for e in ev("say")}
    mine = [f"message {i} from {'one' if me == 1 else 'two'}" for i in range(1, n + 1)]
    theirs = [f"message {i} from {'two' if me == 1 else 'one'}" for i in range(1, n + 1)]
    delivered, failed, received = ev("delivered"), ev("failed"), ev("received")
    if sorted(said.values()) != sorted(mine):
        problems.append(f"robot {me} queued {len(said)} of {n}")
    dids = [e["id"] for e in delivered]
    if sorted(dids) != sorted(said) or len(set(dids)) != len(dids):
        problems.append(f"robot {me}: {len(delivered)} delivered ({len(set(dids))} distinct), {len(failed)} failed of {n}")
    rtexts = [e["text"] for e in received]
    if sorted(rtexts) != sorted(theirs):
        dup = len(rtexts) - len(set(rtexts))
        problems.append(f"robot {me} received {len(rtexts)} ({dup} twice) of the {n} of robot {peer}")
    if any(e["from"] != peer for e in received) or any(t in mine for t in rtexts):
        problems.append(f"robot {me} received a message from its own speaker")
    s = [e for e in log if e.get("event") == "summary"]
    if not s:
        problems.append(f"robot {me}: no summary (exit {rc1 if me == 1 else rc2})")
        continue
    s = s[-1]
    k = s.get("link", {})
    if k.get("address_conflicts", 0):
        problems.append(f"robot {me}: {k['address_conflicts']} address conflicts")
    inp = s.get("input", {})
    if k.get("speaker_underflows", 0) or inp.get("overflows", 0) or inp.get("frames_lost", 0):
        xrun = True
    attempts = [e["attempts"] for e in delivered]
    figures.append(f"robot {me}: delivered {len(delivered)}/{n}, failed {len(failed)}, "
                   f"received {len(rtexts)} ({len(set(rtexts))} distinct), "
                   f"transmissions {k.get('transmissions')}, retries {k.get('retries')}, "
                   f"duplicates acked again {k.get('duplicates')}, self_heard {k.get('self_heard')}, "
                   f"deferred_busy {k.get('deferred_busy')}, refused {k.get('refused')}, "
                   f"max attempts {max(attempts) if attempts else 0}, "
                   f"speaker underflows {k.get('speaker_underflows')}, input overflows "
                   f"{inp.get('overflows')}, frames lost {inp.get('frames_lost')}")
if rc1 or rc2:
    problems.append(f"exit {rc1}, {rc2}")
fig = "; ".join(figures) + f"; {2 * n} messages in {elapsed} s"
if not problems:
    print("ok: " + fig)
elif xrun:
    print("xrun: " + "; ".join(problems) + " | " + fig)
else:
    print("fail: " + "; ".join(problems) + " | " + fig)
PY
}

result=""
for attempt in $(seq $kAttempts); do
  result=$(pair)
  echo "attempt $attempt: $result"
  case $result in ok*|fail*) break ;; esac
done
case $result in
  ok*) echo "PASS: $n acknowledged messages each way between two live robots" ;;
  *) echo "FAIL: $result"; show_err e1; show_err e2; exit 1 ;;
esac
