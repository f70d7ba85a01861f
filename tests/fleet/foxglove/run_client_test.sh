#!/usr/bin/env bash
# The Foxglove bridge's client test (tests/fleet/CMakeLists.txt): installs the pinned client
# (package-lock.json: @foxglove/ws-protocol and ws) into the build directory with npm ci, once per
# lock file, then runs foxglove_client_test.js against argonaut.
#   run_client_test.sh NODE_DIR ARGONAUT
# Exit 0 ok, 1 a failed check or npm/node missing or unreachable in CI (CI=true), 77 (skipped)
# only outside CI when node, npm or the npm registry is unavailable.
set -euo pipefail
src=$(cd "$(dirname "$0")" && pwd)
dir=$1
argonaut=$2
unavailable() {
  echo "foxglove client test: $1" >&2
  if [ "${CI:-}" = true ]; then exit 1; fi
  exit 77
}
command -v node >/dev/null || unavailable "node is not installed (tools/install-deps.sh)"
command -v npm >/dev/null || unavailable "npm is not installed (tools/install-deps.sh)"
mkdir -p "$dir"
if ! cmp -s "$src/package-lock.json" "$dir/package-lock.json" || [ ! -d "$dir/node_modules/ws" ] ||
   [ ! -d "$dir/node_modules/@foxglove/ws-protocol" ]; then
  cp "$src/package.json" "$src/package-lock.json" "$dir/"
  # --cache in the build tree keeps CI's runs independent of the user's ~/.npm.
  npm ci --prefix "$dir" --cache "$dir/.npm-cache" --no-audit --no-fund --ignore-scripts \
      --loglevel=error || { rm -f "$dir/package-lock.json"; unavailable "npm ci failed (is the npm registry reachable?)"; }
fi
NODE_PATH="$dir/node_modules" exec node "$src/foxglove_client_test.js" "$argonaut" "$dir/work"
