#!/usr/bin/env bash
# CAN on a real SocketCAN stack. Runs directly where the host kernel has vcan; otherwise the plan
# is to boot Debian's stock kernel under qemu-system-x86 with a small initramfs (vcan + two
# emulated SJA1000 controllers on a QEMU can-bus). Exits 77 (CTest: skipped) with the reason
# when neither is possible. See docs/SENSORNET.md "CAN tests".
set -u
if ip link add dev snvcan0 type vcan 2>/dev/null; then
  ip link del dev snvcan0
  echo "can_qemu: host has vcan, but the direct vcan runner is not written yet (see docs)"; exit 77
fi
if ! command -v qemu-system-x86_64 >/dev/null 2>&1; then
  echo "can_qemu: SKIPPED: host kernel has no SocketCAN and qemu-system-x86 is not installed"
  echo "          (apt-get install qemu-system-x86; a kernel image comes from linux-image-amd64)"
  exit 77
fi
if [ ! -e /dev/kvm ]; then
  echo "can_qemu: SKIPPED: qemu present but no KVM; the software-emulated boot and the"
  echo "          initramfs builder are not implemented yet (docs/SENSORNET.md, undone items)"
  exit 77
fi
echo "can_qemu: SKIPPED: qemu runner not implemented yet"; exit 77
