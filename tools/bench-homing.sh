#!/usr/bin/env bash
# The homing benchmark (issue 14, "Homing that goes straight"): `argonaut seek --scene N` (audio
# path, not --fast; the scene drawn from N as the issue defines it: seek_world.hpp homing_scene)
# over a range of seeds, one line per run and the totals against the targets.
# Seeds: 1000-1049 are the FITTING range (every constant of SoundSeeking was tuned on them only);
# 1-50 is the SCORING range quoted in docs/MOTION.md and docs/PERFORMANCE.md.
# The seeker hears audio only: the figures come from the true path after the run.
# Usage: tools/bench-homing.sh [FIRST [LAST [path/to/argonaut]]]   (default 1 50; JOBS=2 runs two
#        at a time). Exit 0 when every target is met, 1 otherwise.
set -euo pipefail
first=${1:-1}
last=${2:-50}
A=${3:-build/release/tools/argonaut/argonaut}
jobs=${JOBS:-1}
[ -x "$A" ] || { echo "bench-homing: no argonaut at $A" >&2; exit 2; }
out=$(mktemp)
trap 'rm -f "$out"' EXIT
seq "$first" "$last" | xargs -P "$jobs" -I{} sh -c \
  "'$A' seek --scene {} --quiet --metrics --max-time 60 | grep '^homing:' || true" >> "$out"
sort -n -k3 "$out"
awk -v n_runs=$((last - first + 1)) '
  function f(k) { for (i = 1; i < NF; ++i) if ($i == k) return $(i + 1) + 0; return -1 }
  { n++
    e = f("final_error"); r = f("path_ratio"); t = f("turning"); t0 = f("initial_turn")
    w = f("min_wall"); a = f("arrival"); b = f("budget"); l = f("latency_ms")
    if (f("stopped") == 1 && e <= 0.3) within++
    if (r <= 1.3) ratio_ok++
    if (t <= t0 + 180) turn_ok++
    if (w >= 0.2) wall_ok++
    if (f("stopped") == 1 && a <= b) time_ok++
    if (l >= 0 && l <= 150) lat_ok++
    if (l > lmax) lmax = l
    se += e; if (e > emax) emax = e
    sr += r; if (r > rmax) rmax = r }
  END {
    if (n == 0) { print "bench-homing: no run reported"; exit 1 }
    printf "homing over %d runs (%d asked): within 0.3 m of the stop circle %d (target >= 48 of 50); path ratio <= 1.3: %d (target >= 48); turning <= initial + 180 deg: %d; wall clearance >= robot radius 0.2 m: %d; arrival within budget: %d; latency <= 150 ms: %d (max %.1f ms)\n", n, n_runs, within, ratio_ok, turn_ok, wall_ok, time_ok, lat_ok, lmax
    printf "final error mean %.3f m, max %.3f m; path ratio mean %.3f, max %.3f\n", se / n, emax, sr / n, rmax
    ok = (n == n_runs && within >= 0.96 * n && ratio_ok >= 0.96 * n && turn_ok == n && wall_ok == n && time_ok == n && lat_ok == n)
    exit ok ? 0 : 1 }' "$out"
