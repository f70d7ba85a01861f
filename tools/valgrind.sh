#!/usr/bin/env bash
# Runs `argonaut say`, `listen`, `locate` and `plan` under valgrind (memcheck, full leak check)
# on small generated inputs; exit 1 on the first error valgrind reports. Builds the release
# preset's argonaut first if it is missing. Slow (minutes), so not part of CI:
#   bash tools/valgrind.sh                 # uses build/release/tools/argonaut/argonaut
#   ARGONAUT=/path/to/argonaut bash tools/valgrind.sh
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || bash tools/install-deps.sh
bin=${ARGONAUT:-$PWD/build/release/tools/argonaut/argonaut}
if [ ! -x "$bin" ]; then
  cmake --preset release >/dev/null
  cmake --build --preset release -j "$(nproc)" --target argonaut
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
# Inputs: a short message, and the 4-channel recording of a square 15 cm array hearing it from
# 60 degrees (whole-sample delays), made with sox so that valgrind sees only argonaut.
"$bin" say --out hi.wav "hi" 2>/dev/null
printf '{"mics": [[0.075, 0.075, 0], [-0.075, 0.075, 0], [-0.075, -0.075, 0], [0.075, -0.075, 0]],
 "mount": {"x_m": 0, "y_m": 0, "yaw_deg": 0}}\n' >square.json
for d in 0 10 29 18; do sox hi.wav "d$d.wav" pad "${d}s" 0; done
sox -M d0.wav d10.wav d29.wav d18.wav room.wav
vg=(valgrind --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect
    --track-origins=yes --quiet)
status=0
check() {
  echo "valgrind: argonaut $*"
  if ! "${vg[@]}" "$bin" "$@" >/dev/null; then
    echo "valgrind: FAILED: argonaut $*" >&2
    status=1
  fi
}
check say --out say.wav "hello robot"
check say --alphabet latin --rate 16000 --out latin.wav "HELLO"
check listen hi.wav
check listen --json --alphabet latin latin.wav
check listen --json --array square.json room.wav
check locate room.wav --array square.json --svg tracks.svg
# the issue's 2 m aperture, (+-1, 0), (0, +-1), once reported invalid reads in SrpPhat::estimate
printf '{"mics": [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]}\n' >wide.json
check locate room.wav --array wide.json
check listen --json --array wide.json room.wav
check plan --goal 2,1,1.57 --svg path.svg --csv path.csv
check plan --goal 3,0,0 --obstacle '1,-0.5;2,-0.5;2,0.5;1,0.5' --clearance 0.2 --svg o.svg --csv o.csv
[ "$status" -eq 0 ] && echo "valgrind: clean"
exit "$status"
