#!/usr/bin/env bash
# Builds argonaut and runs the main job: the simulated demo (argonaut demo). Installs what it
# needs first (Debian 12, as root). Extra arguments go to `argonaut demo`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target argonaut
mkdir -p out
exec build/release/tools/argonaut/argonaut demo --out-dir out "$@"
