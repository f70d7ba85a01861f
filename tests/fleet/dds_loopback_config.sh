#!/usr/bin/env bash
# The Cyclone DDS config of every DDS test and bench (docs/FLEET.md, "The network rule"):
# loopback only, no multicast, 127.0.0.1 as the one peer, participant indices for N processes
# (Cyclone's default: indices 0..9; unicast discovery probes one port per index).
#   dds_loopback_config.sh N > cyclone.xml     (then "cyclone_config": "file:///.../cyclone.xml")
set -euo pipefail
n=${1:?usage: dds_loopback_config.sh PROCESSES}
case $n in ''|*[!0-9]*) echo "dds_loopback_config.sh: PROCESSES must be a number" >&2; exit 2;; esac
cat <<XML
<CycloneDDS>
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>$n</MaxAutoParticipantIndex>
      <Peers><Peer Address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
XML
