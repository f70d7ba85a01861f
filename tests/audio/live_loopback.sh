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
# shellcheck source=../support/private_pulse.sh
. "$(dirname "$0")/../support/private_pulse.sh"
cleanup() {
  private_pulse_stop "$work"
  rm -rf "$work"
}
trap cleanup EXIT
private_pulse_start "$work" > "$work/pulse.why" || skip "$(cat "$work/pulse.why")"

"$prog" pulse 48000 1000 2> "$work/stderr.log"
rc=$?
if [ $rc -ne 0 ]; then
  echo "--- stderr (last lines) ---"
  tail -n 20 "$work/stderr.log"
fi
exit $rc
