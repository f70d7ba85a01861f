#!/usr/bin/env bash
# Builds argonaut and runs every test. Installs what it needs first (Debian 12, as root).
#   bash tools/test.sh            release build, all tests (unit + integration)
#   bash tools/test.sh --asan     ASan+UBSan build (the CLI included), unit and CLI regression
#                                 tests (labels unit|cli; not the long integration tests)
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
preset=release
[ "${1:-}" = "--asan" ] && preset=asan
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)"
ctest --preset "$preset"
