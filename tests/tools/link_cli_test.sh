#!/usr/bin/env bash
# The link layer in the CLI, end to end, through a private PulseAudio null sink (as
# live_cli_test.sh): `say --play --ack` and its peer `listen --live --ack-as` share one sink, so
# each hears the other and itself.
#   link_cli_test.sh <argonaut>
# Checks: the usage errors of --ack and --ack-as exit 2 before any device is opened;
# `say --play --from 1 --to 2 --ack` with a peer `listen --live --ack-as 2` exits 0 ("acknowledged by
# 2") and the peer prints the message exactly once; with no peer, `say --to 3 --ack --attempts 2`
# (no --play: --ack implies it)
# exits 1 after saying it twice ("no acknowledgement from 3 after 2 attempt(s)").
# A loaded machine can make the device threads miss deadlines (output underflows, input
# overflows) and damage a frame: the acknowledged exchange is then repeated (up to kAttempts);
# a failure with no xrun reported fails at once.
# Exit 77 (skipped) only when PulseAudio, pactl or the ALSA pulse plugin is not installed.
set -u
argonaut=${1:?usage: link_cli_test.sh <argonaut>}
kAttempts=3

skip() { echo "SKIP: $*"; exit 77; }
command -v pulseaudio >/dev/null 2>&1 || skip "pulseaudio is not installed"
command -v pactl >/dev/null 2>&1 || skip "pactl is not installed"
plugin=$(ls /usr/lib/*/alsa-lib/libasound_module_pcm_pulse.so /usr/lib/alsa-lib/libasound_module_pcm_pulse.so 2>/dev/null | head -n1)
[ -n "$plugin" ] || skip "the ALSA pulse plugin (libasound2-plugins) is not installed"
command -v python3 >/dev/null 2>&1 || { echo "FAIL: python3 is not installed"; exit 1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/argonaut_link_cli.XXXXXX")
# shellcheck source=../support/private_pulse.sh
. "$(dirname "$0")/../support/private_pulse.sh"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  private_pulse_stop "$work"
  rm -rf "$work"
}
trap cleanup EXIT
cd "$work" || exit 1

failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
pass() { echo "ok: $*"; }
show_err() { grep -v -i -e '^ALSA lib' -e 'jack' -e '^Cannot connect' "$1" | tail -n 12; }

# ---- usage errors: exit 2, before any device (no sound server needed) -----------------------
usage() {  # expected-message-part, arguments...
  local want=$1; shift
  "$argonaut" "$@" > /dev/null 2> usage.err
  local rc=$?
  if [ $rc -eq 2 ] && grep -q -- "$want" usage.err; then
    pass "$*: exit 2"
  else
    fail "$*: exit $rc, wanted 2 with \"$want\""; cat usage.err
  fi
}
usage "broadcast" say --play --ack hi
usage "own address" say --play --from 2 --to 2 --ack hi
usage "no --out" say --play --to 2 --ack --out x.wav hi
usage "at most 45 bytes" say --play --to 2 --ack "$(printf 'x%.0s' $(seq 46))"
usage "letter-mode" say --play --to 2 --ack --profile letters HI
usage "--attempts needs --ack" say --play --to 2 --attempts 3 hi
usage "--ack-timeout needs --ack" say --out x.wav --ack-timeout 2 hi
usage "--attempts" say --play --to 2 --ack --attempts 0 hi
usage "--ack-as needs --live" listen --ack-as 2 x.wav
usage "--ack-as" listen --live --ack-as 255
usage "one --profile" listen --live --ack-as 2 --profile default,robust

private_pulse_start "$work" > "$work/pulse.why" || { echo "FAIL: $(cat "$work/pulse.why")"; exit 1; }

wait_listening() {  # pid stderr-file
  for _ in $(seq 600); do
    grep -q "listening on" "$2" && return 0
    kill -0 "$1" 2>/dev/null || return 1
    sleep 0.05
  done
  return 1
}

# ---- an acknowledged message: say exits 0, the peer prints it once --------------------------
result=""
for attempt in $(seq $kAttempts); do
  "$argonaut" listen --live --json --ack-as 2 --seconds 30 > peer.out 2> peer.err &
  lp=$!; pids+=("$lp")
  if ! wait_listening $lp peer.err; then
    wait $lp; fail "listen --live --ack-as 2 did not start (exit $?)"; show_err peer.err; break
  fi
  "$argonaut" say --play --from 1 --to 2 --ack "come here, robot two" > say.out 2> say.err
  rc=$?
  kill -INT $lp; wait $lp; prc=$?
  result=$(python3 - peer.out say.err peer.err $rc $prc <<'PY'
import json, sys
out, say_err, peer_err, rc, prc = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5])
lines = [json.loads(l) for l in open(out) if l.strip()]
got = [l for l in lines if l.get("link") == "received"]
s = open(say_err).read()
xrun = "underflow" in s or "underflow" in open(peer_err).read() or (
    lines and lines[-1].get("overflows", 0) + lines[-1].get("frames_lost", 0) > 0)
texts = [l["text"] for l in got]
if rc == 0 and prc == 0 and "acknowledged by 2" in s and texts == ["come here, robot two"] \
        and got[0]["from"] == 1 and got[0]["to"] == 2:
    print("ok")
elif xrun:
    print(f"xrun: say exit {rc}, peer printed {texts}")
else:
    print(f"fail: say exit {rc}, peer exit {prc}, peer printed {texts}")
PY
)
  echo "attempt $attempt: $result"
  case $result in ok*|fail*) break ;; esac
done
case $result in
  ok*) pass "say --ack --to 2 with a peer listen --ack-as 2: exit 0, the message printed once" ;;
  *) fail "acknowledged message: $result"; show_err say.err; show_err peer.err ;;
esac

# ---- no peer: exit 1 after its retries (--ack implies --play) ---------------------------------
"$argonaut" say --from 1 --to 3 --ack --attempts 2 --ack-timeout 1 "anyone there" \
  > lone.out 2> lone.err
rc=$?
said=$(grep -c "attempt [0-9] of 2 said" lone.err)
if [ $rc -eq 1 ] && grep -q "no acknowledgement from 3 after 2 attempt(s)" lone.err && [ "$said" -eq 2 ]; then
  pass "say --ack with no peer: exit 1 after 2 attempts"
else
  fail "say --ack with no peer: exit $rc, $said attempt(s) said"; show_err lone.err
fi

if [ $failures -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "PASS"
