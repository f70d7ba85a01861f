# Sourced by the live-audio tests and benchmarks: a private PulseAudio daemon with one null sink,
# reached through PortAudio's ALSA "pulse"/"default" device (libasound2-plugins).
#   private_pulse_start WORKDIR   starts it (its own runtime dir under WORKDIR, so it neither
#                                 finds nor disturbs another daemon, and works as root); exports
#                                 PULSE_SINK/PULSE_SOURCE; returns 1 with a reason on stdout
#                                 when the daemon will not start or does not answer
#   private_pulse_stop WORKDIR    stops it (waits up to 5 s)
# The sink is loaded with norewinds=1: a sink that rewinds (to mix a new stream in at once)
# re-renders audio its monitor has already delivered, so a capture of the monitor hears a
# stretch of sound twice when a stream starts; a microphone never does that (seen: the first
# message after arecord or a 100 ms-buffered listen --live started came back undecodable).
private_pulse_start() {
  local work=$1
  export PULSE_RUNTIME_PATH=$work/run XDG_RUNTIME_DIR=$work/run HOME=$work
  export JACK_NO_START_SERVER=1  # PortAudio's JACK host API would try to start a JACK server
  mkdir -p "$PULSE_RUNTIME_PATH"
  chmod 700 "$PULSE_RUNTIME_PATH"
  cat > "$work/argonaut.pa" <<'PA'
load-module module-native-protocol-unix
load-module module-null-sink sink_name=argonaut_null rate=48000 channels=1 norewinds=1
set-default-sink argonaut_null
set-default-source argonaut_null.monitor
PA
  pulseaudio -D --exit-idle-time=-1 -n -F "$work/argonaut.pa" --use-pid-file=yes \
    --log-target="file:$work/pulse.log" >/dev/null 2>&1 || {
    tail -n 5 "$work/pulse.log" 2>/dev/null
    echo "pulseaudio is installed but would not start"
    return 1
  }
  for _ in $(seq 100); do pactl info >/dev/null 2>&1 && break; sleep 0.1; done
  pactl info >/dev/null 2>&1 || { echo "pulseaudio started but does not answer"; return 1; }
  export PULSE_SINK=argonaut_null PULSE_SOURCE=argonaut_null.monitor
}

private_pulse_stop() {
  local work=$1 pid
  [ -f "$work/run/pid" ] || return 0
  pid=$(cat "$work/run/pid")
  kill "$pid" 2>/dev/null
  for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
}
