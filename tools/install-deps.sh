#!/usr/bin/env bash
# Installs every Debian 12 package argonaut needs to build, test, fuzz and run its demo.
# Idempotent: a package that is already installed is left alone. Run as root (or with sudo).
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config clang libclang-rt-14-dev
  # audio/ and DSP
  libsndfile1-dev libsoxr-dev libfftw3-dev libeigen3-dev portaudio19-dev
  # phonemes/ forward error correction (Reed-Solomon, Viterbi)
  libfec-dev
  # sensornet/
  libboost1.81-dev libmodbus-dev libserial-dev socat
  # sensornet/ CAN tests: Debian's kernel under qemu with a busybox initramfs (can_qemu.sh).
  # linux-image-amd64 puts the guest kernel in /boot and its CAN modules in /lib/modules, so
  # the test fetches nothing; it is never booted on this machine.
  qemu-system-x86 busybox-static iproute2 linux-image-amd64
  # tools/ and tests
  libcli11-dev nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev
  # the CLI tests (tests/tools/cli_test.py) and the valgrind check (tools/valgrind.sh)
  python3 time valgrind
  # test-time signals and live-audio loopback (live_loopback.sh starts its own PulseAudio with
  # a null sink and reaches it through the ALSA pulse plugin; pactl checks that it answers)
  espeak-ng sox pulseaudio pulseaudio-utils libasound2-plugins alsa-utils
  # tools/bench-live.sh paces the loopback messages with bc
  bc
  # the Python module (tools/python): bindings, its tests, type-stub check and examples' plots
  pybind11-dev python3-numpy python3-pytest python3-mypy python3-matplotlib
  # the fleet bridges (tools/fleet, docs/FLEET.md): Cyclone DDS and its idlc type generator,
  # libmosquitto with a broker and clients for the tests (the tests start their own broker on
  # loopback; Debian's service is not used), node/npm for the Foxglove client test
  cyclonedds-dev cyclonedds-tools libmosquitto-dev mosquitto mosquitto-clients
  # SVG checks in tests (xmllint) and looking at plots as PNG (rsvg-convert)
  libxml2-utils librsvg2-bin
)

# node and npm for the Foxglove client test: any node >= 18 will do (NodeSource's nodejs, which
# bundles npm, conflicts with Debian's npm package, so Debian's pair is installed only when no
# node is there at all)
command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
