#!/usr/bin/env bash
# CAN on a real SocketCAN stack, with sensornet_can_socket (can_socket_run.cpp) as the program.
#   can_qemu.sh RUNNER [FRAMES]        FRAMES = CAN frames per flat-out run (default 10000, CI)
# Where the host kernel has vcan, runs directly on a vcan interface. Otherwise boots Debian's
# stock kernel (linux-image-amd64, installed by tools/install-deps.sh into /boot and
# /lib/modules; nothing is downloaded at test time) under qemu-system-x86_64 (software
# emulation) with a small initramfs: busybox-static, the CAN modules, iproute2's ip, the runner
# and their shared libraries. Inside: flat-out and bus-off runs on vcan0, then on two emulated
# SJA1000 controllers (QEMU kvaser_pci) on one QEMU can-bus (can0 -> can1). The guest prints
# "can_socket: ..." lines; this script passes them on and fails unless every run says RESULT ok.
# When neither path is available it exits 77 (CTest: skipped) with the reason, except under
# CI=true, where a missing prerequisite is a failure (exit 1). ARGONAUT_CAN_KERNEL=<vmlinuz>
# picks another kernel (its modules must be in /lib/modules/<version>).
# docs/SENSORNET.md "CAN tests" has the figures.
set -u
runner=${1:?usage: can_qemu.sh RUNNER [FRAMES]}
frames=${2:-10000}
# The benchmark run (1e5 frames, docs/SENSORNET.md) holds bus-off reporting to the latency
# targets; the ctest run (1e4) to looser bounds, as it shares a loaded machine.
bench=""
[ "$frames" -ge 100000 ] && bench=--bench
runner=$(readlink -f "$runner")
[ -x "$runner" ] || { echo "can_qemu: runner $runner not built"; exit 1; }
work=${CAN_QEMU_DIR:-$(dirname "$runner")/can_qemu}
mkdir -p "$work"

# A missing prerequisite: skipped (77) on a developer's machine, a failure in CI.
skip() {
  if [ "${CI:-}" = true ]; then
    echo "can_qemu: FAILED (CI=true: a skip is a failure): $*"
    exit 1
  fi
  echo "can_qemu: SKIPPED: $*"
  exit 77
}

check_results() {  # $1 = log, $2 = expected number of runs
  grep -a '^can_socket: ' "$1" | tr -d '\r'
  local ok fail
  ok=$(grep -a -c '^can_socket: RESULT ok' "$1")
  fail=$(grep -a -c '^can_socket: RESULT fail' "$1")
  echo "can_qemu: $ok of $2 runs ok, $fail failed"
  [ "$ok" -eq "$2" ] && [ "$fail" -eq 0 ]
}

# 1. The host kernel has vcan: run directly.
if ip link add dev snvcan0 type vcan 2>/dev/null || { modprobe vcan 2>/dev/null && ip link add dev snvcan0 type vcan 2>/dev/null; }; then
  ip link set snvcan0 up
  log=$work/host.log
  { "$runner" --tx snvcan0 --rx snvcan0 --frames "$frames"; "$runner" --busoff --tx snvcan0 --rx snvcan0 $bench; } >"$log" 2>&1
  ip link del dev snvcan0
  echo "can_qemu: host vcan"
  check_results "$log" 2; exit $?
fi

# 2. Otherwise under qemu.
command -v qemu-system-x86_64 >/dev/null 2>&1 ||
  skip "host kernel has no SocketCAN (vcan) and qemu-system-x86 is not installed (tools/install-deps.sh)"
[ -x /bin/busybox ] && ! ldd /bin/busybox >/dev/null 2>&1 ||
  skip "no static /bin/busybox (install busybox-static, tools/install-deps.sh)"
iproute=$(command -v ip) || skip "iproute2's ip not found"

# The newest installed Debian kernel (linux-image-amd64 -> linux-image-6.1.0-*-amd64).
vmlinuz=${ARGONAUT_CAN_KERNEL:-$(ls /boot/vmlinuz-*-amd64 2>/dev/null | sort -V | tail -n1)}
[ -n "$vmlinuz" ] && [ -r "$vmlinuz" ] ||
  skip "no Debian kernel in /boot (apt-get install linux-image-amd64, tools/install-deps.sh)"
kver=${vmlinuz##*/vmlinuz-}
mods=/lib/modules/$kver/kernel
[ -d "$mods" ] || skip "no modules for kernel $kver in /lib/modules"

# The initramfs: rebuilt each run (the runner may have changed), in under a second.
root=$work/initramfs
rm -rf "$root" && mkdir -p "$root"/{bin,proc,sys,dev,tmp,mod}
cp /bin/busybox "$root/bin/"
for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko \
         drivers/net/can/sja1000/sja1000.ko drivers/net/can/sja1000/kvaser_pci.ko; do
  f=$mods/$m
  [ -f "$f" ] || f=$(ls "$f".* 2>/dev/null | head -n1)
  [ -f "$f" ] || skip "module $m missing from $kver"
  case $f in
    *.xz) xz -dc "$f" >"$root/mod/$(basename "$m")" ;;
    *.zst) zstd -qdc "$f" >"$root/mod/$(basename "$m")" ;;
    *) cp "$f" "$root/mod/" ;;
  esac
done
cp "$runner" "$root/bin/can_socket"
mkdir -p "$root/sbin" && cp "$iproute" "$root/sbin/ip"  # called as /sbin/ip: busybox has an ip too
for bin in "$runner" "$iproute"; do  # their shared libraries, at the same paths
  for lib in $(ldd "$bin" | awk '/=> \//{print $3} /^\t\/lib/{print $1}'); do
    cp -L --parents "$lib" "$root/" 2>/dev/null
  done
done
cat >"$root/init" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev
for m in can can-raw can-dev vcan sja1000 kvaser_pci; do insmod /mod/\$m.ko || echo "can_qemu-guest: insmod \$m failed"; done
/sbin/ip link add dev vcan0 type vcan && /sbin/ip link set vcan0 up
can_socket --tx vcan0 --rx vcan0 --frames $frames
can_socket --busoff --tx vcan0 --rx vcan0 $bench
/sbin/ip link set can0 type can bitrate 1000000 && /sbin/ip link set can0 up
/sbin/ip link set can1 type can bitrate 1000000 && /sbin/ip link set can1 up
can_socket --tx can0 --rx can1 --frames $frames
can_socket --busoff --tx can0 --rx can1 $bench
/sbin/ip -s -d link show can1 | head -n 12
echo "can_qemu-guest: done"
poweroff -f
INIT
chmod +x "$root/init"
( cd "$root" && find . | /bin/busybox cpio -o -H newc 2>/dev/null | gzip -1 >"$work/initramfs.cpio.gz" )

log=$work/guest.log
start=$(date +%s)
timeout 280 qemu-system-x86_64 -nographic -no-reboot -m 512 -smp 1 \
  -kernel "$vmlinuz" -initrd "$work/initramfs.cpio.gz" \
  -append 'console=ttyS0 panic=-1 loglevel=3' \
  -object can-bus,id=canbus0 \
  -device kvaser_pci,canbus=canbus0 -device kvaser_pci,canbus=canbus0 \
  -net none >"$log" 2>&1 </dev/null
rc=$?
echo "can_qemu: qemu (kernel $kver, TCG) exited $rc after $(( $(date +%s) - start )) s; log $log"
grep -a -E 'can_qemu-guest|insmod|RTNETLINK|Cannot' "$log" | tr -d '\r'
check_results "$log" 4
