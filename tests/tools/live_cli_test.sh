#!/usr/bin/env bash
# Live audio in the CLI, end to end, through a private PulseAudio daemon with a null sink (set up
# as tests/audio/live_loopback.sh does): `say --play` plays into the sink, `listen --live` hears
# its monitor through PortAudio's ALSA "pulse"/"default" device.
#   live_cli_test.sh <argonaut>
# Checks: `devices` lists the pulse device; --device 99999 exits 1 naming the index; three
# messages played are all decoded by one `listen --live --json --seconds N`, with 0 overflows,
# underflows and lost frames; SIGINT stops `listen --live` with exit 0 after the message still in
# the receiver and the final counters object; a WAV through `cat` and `sox` into `listen -`, and
# `arecord` from the device into `listen -`, give the messages of the file (same texts, same
# times within one hop); the sound server dying under `listen --live` is exit 1 with the reason.
#
# A loaded machine (both cores busy) can make the device threads miss deadlines: PortAudio then
# reports overflows (listen) or output underflows (say), and a message played across one may be
# damaged. Such an attempt is repeated (up to kAttempts); a failure without any xrun reported
# fails at once, since nothing but our code explains it.
# Exit 77 (skipped) only when PulseAudio, pactl or the ALSA pulse plugin is not installed: a
# daemon that is installed but will not start is a failure (in CI a skip is a failure anyway).
set -u
argonaut=${1:?usage: live_cli_test.sh <argonaut>}
kAttempts=3

skip() { echo "SKIP: $*"; exit 77; }
command -v pulseaudio >/dev/null 2>&1 || skip "pulseaudio is not installed"
command -v pactl >/dev/null 2>&1 || skip "pactl is not installed"
plugin=$(ls /usr/lib/*/alsa-lib/libasound_module_pcm_pulse.so /usr/lib/alsa-lib/libasound_module_pcm_pulse.so 2>/dev/null | head -n1)
[ -n "$plugin" ] || skip "the ALSA pulse plugin (libasound2-plugins) is not installed"
for tool in sox arecord python3; do
  command -v $tool >/dev/null 2>&1 || { echo "FAIL: $tool is not installed (tools/install-deps.sh)"; exit 1; }
done

work=$(mktemp -d "${TMPDIR:-/tmp}/argonaut_live_cli.XXXXXX")
# shellcheck source=../support/private_pulse.sh
. "$(dirname "$0")/../support/private_pulse.sh"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  private_pulse_stop "$work"
  rm -rf "$work"
}
trap cleanup EXIT
private_pulse_start "$work" > "$work/pulse.why" || { echo "FAIL: $(cat "$work/pulse.why")"; exit 1; }
cd "$work" || exit 1

failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
pass() { echo "ok: $*"; }
# PortAudio's probing notes (ALSA, JACK) are not ours: left out of what is shown.
show_err() { grep -v -i -e '^ALSA lib' -e 'jack' -e '^Cannot connect' "$1" | tail -n 8; }

# Waits (up to 30 s) until `listen`/`locate` says it is listening (audio flows), or it exited.
wait_listening() {  # pid stderr-file
  for _ in $(seq 600); do
    grep -q "listening on" "$2" && return 0
    kill -0 "$1" 2>/dev/null || return 1
    sleep 0.05
  done
  return 1
}

# ---- devices ---------------------------------------------------------------------------------
"$argonaut" devices > devices.txt 2> devices.err
rc=$?
if [ $rc -eq 0 ] && grep -qE '^ +[0-9]+  pulse ' devices.txt; then
  pass "devices lists the pulse device"
else
  fail "devices (exit $rc) does not list pulse:"; cat devices.txt; show_err devices.err
fi
"$argonaut" devices --json > devices.json 2>/dev/null
python3 - devices.json <<'PY' && pass "devices --json: pulse with input and output channels" || fail "devices --json"
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
p = [r for r in rows if r["name"] == "pulse"]
assert p and p[0]["input_channels"] > 0 and p[0]["output_channels"] > 0, rows
assert all(set(r) >= {"index", "name", "host_api", "input_channels", "output_channels",
                      "default_rate_hz"} for r in rows)
PY

# ---- --device 99999: exit 1 with a message naming it ----------------------------------------
for cmd in "listen --live --seconds 1" "say --play hi" "locate --live --seconds 1 --array pair.json"; do
  echo '{"mics": [[0, 0.1, 0], [0, -0.1, 0]]}' > pair.json
  # shellcheck disable=SC2086
  "$argonaut" $cmd --device 99999 > /dev/null 2> bad.err
  rc=$?
  if [ $rc -eq 1 ] && grep -q "no device with index 99999" bad.err; then
    pass "$cmd --device 99999: exit 1, named"
  else
    fail "$cmd --device 99999: exit $rc"; show_err bad.err
  fi
done
"$argonaut" listen --live --device no-such-device-xyz --seconds 1 > /dev/null 2> bad.err
rc=$?
{ [ $rc -eq 1 ] && grep -q 'no input device matches "no-such-device-xyz"' bad.err; } &&
  pass "--device NAME that matches nothing: exit 1, named" || { fail "--device NAME: exit $rc"; show_err bad.err; }
"$argonaut" listen --live x.wav > /dev/null 2>&1
rc=$?
[ $rc -eq 2 ] && pass "--live with a file: exit 2" || fail "--live with a file: exit $rc"

# ---- three messages played, all decoded, no overflow ----------------------------------------
texts=("first live message" "second live message" "third live message")
# Checks listen --json output ($1), say's stderr ($2): prints "ok", "xrun" or "fail: why".
check_live() {
  python3 - "$1" "$2" "$3" "${@:4}" <<'PY'
import json, sys
out, say_err, need_last = sys.argv[1], sys.argv[2], sys.argv[3] == "last"
want = sys.argv[4:]
lines = [json.loads(l) for l in open(out) if l.strip()]
if not lines or "overflows" not in lines[-1]:
    print("fail: no final counters object"); sys.exit()
c = lines[-1]
heard = [l.get("text") for l in lines[:-1] if l.get("ok")]
xrun = c["overflows"] or c["underflows"] or c["frames_lost"] or "underflow" in open(say_err).read()
if heard == want and not xrun:
    print("ok")
elif xrun:
    print(f"xrun: heard {heard}, counters {c}")
else:
    print(f"fail: heard {heard}, wanted {want}; counters {c}")
PY
}
result=""
for attempt in $(seq $kAttempts); do
  : > say.err
  "$argonaut" listen --live --json --seconds 14 > live.out 2> live.err &
  lp=$!; pids+=("$lp")
  if ! wait_listening $lp live.err; then
    wait $lp; fail "listen --live did not start (exit $?)"; show_err live.err; break
  fi
  # The first one also written with --out: the file holds what was played.
  "$argonaut" say --play --out played1.wav "${texts[0]}" 2>> say.err || echo "say exit $?" >> say.err
  for t in "${texts[@]:1}"; do "$argonaut" say --play "$t" 2>> say.err || echo "say exit $?" >> say.err; done
  wait $lp
  rc=$?
  result=$(check_live live.out say.err last "${texts[@]}")
  [ $rc -eq 0 ] || result="fail: listen exit $rc"
  echo "attempt $attempt: $result"
  case $result in ok*|fail*) break ;; esac
done
[ "$("$argonaut" listen played1.wav 2>/dev/null)" = "${texts[0]}" ] &&
  pass "say --play --out: the file holds the message played" || fail "say --play --out: the file"
case $result in
  ok*) pass "3 messages played, 3 decoded by listen --live --seconds 14, 0 overflows" ;;
  *) fail "3 messages: $result"; show_err live.err; show_err say.err ;;
esac

# ---- SIGINT: exit 0, the message in the receiver decoded, counters printed ------------------
for attempt in $(seq $kAttempts); do
  : > say.err
  "$argonaut" listen --live --json > int.out 2> int.err &
  lp=$!; pids+=("$lp")
  if ! wait_listening $lp int.err; then
    wait $lp; fail "listen --live did not start (exit $?)"; show_err int.err; break
  fi
  "$argonaut" say --play "stop right after me" 2>> say.err
  # At once: the end of the frame is still in the receiver (or on its way), and Ctrl-C must
  # not lose it.
  kill -INT $lp
  wait $lp
  rc=$?
  result=$(check_live int.out say.err last "stop right after me")
  [ $rc -eq 0 ] || result="fail: listen exit $rc after SIGINT"
  echo "attempt $attempt: $result"
  case $result in ok*|fail*) break ;; esac
done
case $result in
  ok*) pass "SIGINT: exit 0, the message decoded, final counters object" ;;
  *) fail "SIGINT: $result"; show_err int.err ;;
esac

# ---- an array: listen --live --array (channels default to its microphones), locate --live ----
# The null sink is mono, so both "microphones" hear the same signal: the bearing is whatever a
# zero delay gives; what is checked is the wiring (two channels, a bearing, the counters).
for attempt in $(seq $kAttempts); do
  : > say.err
  "$argonaut" listen --live --json --array pair.json --seconds 6 > arr.out 2> arr.err &
  lp=$!; pids+=("$lp")
  "$argonaut" locate --live --json --array pair.json --seconds 6 > loc.out 2> loc.err &
  cp=$!; pids+=("$cp")
  wait_listening $lp arr.err && wait_listening $cp loc.err
  "$argonaut" say --play "where am i" 2>> say.err
  wait $lp; rl=$?
  wait $cp; rc=$?
  result=$(check_live arr.out say.err last "where am i")
  if [ $rl -ne 0 ] || [ $rc -ne 0 ]; then result="fail: listen exit $rl, locate exit $rc"; fi
  case $result in
    ok*)
      python3 - arr.out loc.out arr.err <<'PY' || result="fail: array output"
import json, sys
msg = json.loads(open(sys.argv[1]).readline())
assert msg["bearing_deg"] is not None and msg["channel"] == 0, msg
assert "2 channel(s)" in open(sys.argv[3]).read()
loc = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
assert len(loc) >= 5 and all("azimuth_deg" in l for l in loc[:-1]), loc[:3]
last = loc[-1]
assert "final_azimuths_deg" in last and last["overflows"] == 0 and last["frames_lost"] == 0, last
assert last["source"].startswith("live:"), last
PY
      ;;
  esac
  echo "attempt $attempt: $result"
  case $result in ok*|fail*) break ;; esac
done
case $result in
  ok*) pass "listen --live --array: 2 channels, a bearing; locate --live: bearings, final object with counters" ;;
  *) fail "array: $result"; show_err arr.err; show_err loc.err ;;
esac

# ---- a WAV through a pipe decodes like the file ---------------------------------------------
"$argonaut" say --out a.wav "piped one" 2>/dev/null
"$argonaut" say --out b.wav --profile robust "piped two" 2>/dev/null
sox a.wav b.wav two.wav 2>/dev/null
profiles="--profile=default,robust"
# shellcheck disable=SC2086
"$argonaut" listen --json $profiles two.wav > file.out 2>/dev/null
cat two.wav | "$argonaut" listen --json $profiles - > cat.out 2>/dev/null
sox two.wav -t wav - 2>/dev/null | "$argonaut" listen --json $profiles - > sox.out 2>/dev/null
same_messages() {  # reference, candidate, hop seconds
  python3 - "$@" <<'PY'
import json, sys
ref = [json.loads(l) for l in open(sys.argv[1])]
got = [json.loads(l) for l in open(sys.argv[2])]
hop = float(sys.argv[3])
if not got or got[-1].get("source") != "-" or got[-1]["overflows"] != 0:
    print(f"no final counters object for -: {got[-1:]}"); sys.exit(1)
got = got[:-1]
key = lambda m: (m.get("text"), m["from"], m["profile"])
if [key(m) for m in ref] != [key(m) for m in got] or len(ref) != 2:
    print(f"messages differ: {[key(m) for m in ref]} vs {[key(m) for m in got]}"); sys.exit(1)
for r, g in zip(ref, got):
    if abs(r["start_s"] - g["start_s"]) > hop or abs(r["end_s"] - g["end_s"]) > hop:
        print(f"times differ by more than {hop} s: {r} vs {g}"); sys.exit(1)
PY
}
same_messages file.out cat.out 0 && pass "cat two.wav | listen -: the file's messages, same times" ||
  fail "cat | listen -"
same_messages file.out sox.out 0 && pass "sox two.wav -t wav - | listen -: the file's messages, same times" ||
  fail "sox | listen -"

# ---- Ctrl-C on a pipe that stays open: exit 0, what arrived decoded, the counters last ------
# (the stream's writer keeps the pipe open: the blocked read must give way to the signal)
( cat a.wav; exec sleep 30 ) | "$argonaut" listen --json - > pipeint.out 2> pipeint.err &
pp=$!                     # the pipeline's last process: listen
wpid=$(jobs -p | tail -n 1)  # its first: the writer, then sleeping
for _ in $(seq 100); do grep -q '"text"' pipeint.out 2>/dev/null && break; sleep 0.1; done
kill -INT $pp
wait $pp; rc=$?
kill "$wpid" 2>/dev/null
if [ $rc -eq 0 ] && grep -q '"text":"piped one"' pipeint.out &&
   tail -n 1 pipeint.out | grep -q '"overflows"'; then
  pass "Ctrl-C on listen - with the pipe still open: exit 0, the message, the counters last"
else
  fail "Ctrl-C on listen -: exit $rc"; cat pipeint.out; show_err pipeint.err
fi

# ---- arecord from the device into listen - --------------------------------------------------
# The live form of the pipe: arecord captures the monitor while say --play plays the file's
# messages; listen - must print both, at the times they were played (one hop = 4096 frames).
for attempt in $(seq $kAttempts); do
  : > say.err
  rm -f arec.wav
  arecord -q -D pulse -f FLOAT_LE -r 48000 -c 1 -t wav -d 10 2> arecord.err | tee arec.wav |
    "$argonaut" listen --json $profiles - > arec.out 2> arec.err &
  ap=$!; pids+=("$ap")
  # The capture takes a second or more to start: play once audio flows (0.1 s of it is in).
  for _ in $(seq 600); do
    [ "$(stat -c %s arec.wav 2>/dev/null || echo 0)" -gt 19200 ] && break
    sleep 0.05
  done
  "$argonaut" say --play "piped one" 2>> say.err
  "$argonaut" say --play --profile robust "piped two" 2>> say.err
  wait $ap
  result=$(check_live arec.out say.err last "piped one" "piped two")
  echo "attempt $attempt: $result"
  case $result in ok*|fail*) break ;; esac
done
case $result in
  ok*) pass "arecord | listen -: both messages" ;;
  *) fail "arecord | listen -: $result"; show_err arec.err; show_err arecord.err ;;
esac

# ---- the robot runtime on a live device: robot.json "source": "live" ------------------------
"$argonaut" robot --print-example sim | python3 -c "
import json, sys
c = json.load(sys.stdin)
c['array'] = {'mics': [[0, 0.1, 0], [0, -0.1, 0]], 'mount': {'x_m': 0, 'y_m': 0, 'yaw_deg': 0}}
c['audio'] = {'source': 'live', 'capture': {'device': 'pulse', 'rate_hz': 48000, 'channels': 2}}
json.dump(c, open('robot-live.json', 'w'))"
for attempt in $(seq $kAttempts); do
  : > say.err
  "$argonaut" robot -c robot-live.json --json --no-stdin --seconds 9 > robot.out 2> robot.err &
  rp=$!; pids+=("$rp")
  sleep 3  # the device opens and audio flows (1-2 s through the ALSA pulse plugin)
  "$argonaut" say --play --from 1 --to 2 "B, come to me" 2>> say.err
  wait $rp; rc=$?
  if [ $rc -ne 0 ]; then result="fail: robot exit $rc"
  elif grep -q '"event":"heard".*"text":"B, come to me"' robot.out &&
       grep -q '"event":"bearing".*"node":"hearing"' robot.out; then result="ok"
  elif grep -q underflow say.err; then result="xrun"
  else result="fail: nothing heard"; fi
  echo "attempt $attempt: $result"
  case $result in ok*|fail*) break ;; esac
done
case $result in
  ok*) pass "robot with a live capture device: the call heard and located" ;;
  *) fail "robot live: $result"; show_err robot.err; tail -n 5 robot.out ;;
esac

# ---- the device goes away: exit 1 with the reason, not a hang --------------------------------
# Last, as it ends the daemon.
"$argonaut" listen --live --json > gone.out 2> gone.err &
lp=$!; pids+=("$lp")
if wait_listening $lp gone.err; then
  kill "$(cat "$PULSE_RUNTIME_PATH/pid")"
  for _ in $(seq 200); do kill -0 $lp 2>/dev/null || break; sleep 0.05; done
  if kill -0 $lp 2>/dev/null; then
    fail "listen --live still runs 10 s after the sound server died"; kill -INT $lp
  fi
  wait $lp
  rc=$?
  { [ $rc -eq 1 ] && grep -q "the device stopped delivering audio" gone.err; } &&
    pass "the sound server dies: exit 1, the reason on stderr" ||
    { fail "sound server gone: exit $rc"; show_err gone.err; }
else
  fail "listen --live did not start"; show_err gone.err
fi

if [ $failures -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "PASS"
