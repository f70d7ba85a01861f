#!/usr/bin/env bash
# Live-audio integration test: a private PulseAudio daemon with a null sink, reached through
# PortAudio's ALSA backend and the "pulse" ALSA device (libasound2-plugins). Plays a tone into
# the sink and records it back from argonaut_null.monitor.
#   live_loopback.sh <audio_live_loopback binary>
# Exit 77 (skipped) when PulseAudio or the ALSA pulse plugin is missing or will not start.
set -u
prog=${1:?usage: live_loopback.sh <audio_live_loopback>}

skip() { echo "SKIP: $*"; exit 77; }
command -v pulseaudio >/dev/null 2>&1 || skip "pulseaudio is not installed"
command -v pactl >/dev/null 2>&1 || skip "pactl is not installed"
plugin=$(ls /usr/lib/*/alsa-lib/libasound_module_pcm_pulse.so /usr/lib/alsa-lib/libasound_module_pcm_pulse.so 2>/dev/null | head -n1)
[ -n "$plugin" ] || skip "the ALSA pulse plugin (libasound2-plugins) is not installed"

work=$(mktemp -d "${TMPDIR:-/tmp}/argonaut_pulse.XXXXXX")
# A private daemon: its own runtime dir, so it neither finds nor disturbs another one, and
# works as root (no --system needed: -n skips default.pa, -F loads only our modules).
export PULSE_RUNTIME_PATH=$work/run XDG_RUNTIME_DIR=$work/run HOME=$work
mkdir -p "$PULSE_RUNTIME_PATH"
chmod 700 "$PULSE_RUNTIME_PATH"
cat > "$work/argonaut.pa" <<'PA'
load-module module-native-protocol-unix
load-module module-null-sink sink_name=argonaut_null rate=48000 channels=1
set-default-sink argonaut_null
set-default-source argonaut_null.monitor
PA
cleanup() {
  if [ -f "$PULSE_RUNTIME_PATH/pid" ]; then
    pid=$(cat "$PULSE_RUNTIME_PATH/pid")
    kill "$pid" 2>/dev/null
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  fi
  rm -rf "$work"
}
trap cleanup EXIT

pulseaudio -D --exit-idle-time=-1 -n -F "$work/argonaut.pa" --use-pid-file=yes \
  --log-target="file:$work/pulse.log" >/dev/null 2>&1 || {
  cat "$work/pulse.log" 2>/dev/null | tail -n 5
  skip "pulseaudio would not start here"
}
for _ in $(seq 50); do pactl info >/dev/null 2>&1 && break; sleep 0.1; done
pactl info >/dev/null 2>&1 || skip "pulseaudio started but does not answer"
# Route the ALSA pulse plugin to our sink and its monitor explicitly as well.
export PULSE_SINK=argonaut_null PULSE_SOURCE=argonaut_null.monitor

"$prog" pulse 48000 1000 2> "$work/stderr.log"
rc=$?
if [ $rc -ne 0 ]; then
  echo "--- stderr (last lines) ---"
  tail -n 20 "$work/stderr.log"
fi
exit $rc
