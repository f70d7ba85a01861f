#!/usr/bin/env bash
# CLI regression tests of `argonaut plan` and `argonaut seek` (issue 9): bad numbers are usage
# errors (exit 2), an output that cannot be written is exit 1 with its path named, nothing is
# written unless asked, and the README's and --help's examples of both commands run.
# Usage: cli_plan_seek_test.sh path/to/argonaut path/to/README.md
set -u
ARGONAUT=$(realpath "$1")
README=$(realpath "$2")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# expect CODE CMD...: runs CMD, checks its exit code; stderr is kept in $work/err
expect() {
  local want=$1
  shift
  "$@" >"$work/out" 2>"$work/err"
  local got=$?
  if [ "$got" -ne "$want" ]; then
    fail "exit $got (want $want): $*"
    sed 's/^/    stderr: /' "$work/err" | head -5 >&2
  fi
}

# expect_empty_dir CMD...: runs CMD (any exit code) in an empty directory, which must stay empty
expect_empty_dir() {
  local d
  d=$(mktemp -d "$work/empty.XXXX")
  (cd "$d" && "$@" >/dev/null 2>&1)
  if [ -n "$(ls -A "$d")" ]; then fail "wrote $(ls -A "$d" | tr '\n' ' ')without being asked: $*"; fi
}

A=$ARGONAUT

# --- plan: bad numbers -> 2 ----------------------------------------------------------------
for bad in "--goal 1e9,0,0" "--goal nan,0,0" "--goal 1,inf,0" "--goal 1,0,1e9" "--goal 1,0" \
           "--goal 1,0,0,0" "--goal 2,1,0 --cruise nan" "--goal 2,1,0 --cruise -0.4" \
           "--goal 2,1,0 --cruise 0" "--goal 2,1,0 --cruise 5" "--goal 2,1,0 --radius inf" \
           "--goal 2,1,0 --radius -0.05" "--goal 2,1,0 --half-track 0" "--goal 2,1,0 --wmax nan" \
           "--goal 2,1,0 --wmax 1e300" "--goal 2,1,0 --train -1" "--goal 2,1,0 --train 1000000" \
           "--goal 2,1,0 --train 4 --hinge-d nan" "--goal 2,1,0 --train 4 --hinge-c -1" \
           "--goal 3,0,0 --obstacle 1,-0.5;2,nan;2,0.5 --clearance 0.2" \
           "--goal 3,0,0 --obstacle 1,-0.5;2,-0.5;2,0.5 --clearance inf" \
           "--goal 3,0,0 --obstacle 1e9,0;1e9,1 --clearance 0.2" \
           "--goal 3,0,0 --obstacle 1,1" "--start nan,0,0 --goal 1,0,0" \
           "--goal 1000,1000,0 --cruise 0.01" "--goal 1000,0,0 --goal -1000,0,0" \
           "--goal 3,0,0 --obstacle $(seq -s ';' 1 202 | sed 's/\([0-9]*\)/\1,0/g')"; do
  # shellcheck disable=SC2086  # word splitting of the option list is intended
  expect 2 "$A" plan $bad
  grep -q "argonaut plan\|--train\|--goal\|expect" "$work/err" || fail "plan $bad: no message"
done

# --- seek: bad numbers -> 2 ----------------------------------------------------------------
for bad in "--max-time 1e9" "--max-time nan" "--max-time -1" "--max-time inf" "--period 0" \
           "--period nan" "--stop -1" "--stop nan" "--stop 100" "--snr nan" "--snr 1e9" \
           "--noise-deg -1" "--noise-deg nan" "--rt60 nan" "--rt60 -1" "--start 1" \
           "--start 1,2,3,4" "--start 1,1,nan" "--start 1,1,1e9" "--start nan,1" "--start 0,0" \
           "--start 1,x" "--source 4,3,1" "--source 4" "--source 100,3" "--source inf,3" \
           "--seed -1" "--scene -1" "--scene x" "--scene 1.5" "--room 1,2" "--room 0.5,3,3" \
           "--room 60,3,3" "--room nan,3,3" "--scene 1 --source 9.9,1"; do
  # shellcheck disable=SC2086
  expect 2 "$A" seek --fast --quiet $bad
  [ -s "$work/err" ] || fail "seek $bad: no message"
done
expect 2 "$A" seek --max-time 200 --quiet  # audio mode: at most 120 s (memory)

# --- unwritable outputs -> 1, the path named --------------------------------------------------
expect 1 "$A" plan --goal 2,1,0 --csv /nonexistent-dir/x.csv --svg .
grep -q "/nonexistent-dir/x.csv" "$work/err" || fail "plan: unwritable CSV path not named"
expect 1 "$A" plan --goal 2,1,0 --svg .
grep -q "plan: \.: cannot write" "$work/err" || fail "plan: unwritable SVG path not named"
grep -q "wrote" "$work/out" && fail "plan: says 'wrote' although writing failed"
expect 1 "$A" seek --fast --quiet --source 4,3 --start 1,1 --csv /nonexistent-dir/s.csv
grep -q "/nonexistent-dir/s.csv" "$work/err" || fail "seek: unwritable CSV path not named"
expect 1 "$A" seek --fast --quiet --source 4,3 --start 1,1 --svg "$work"
grep -q "$work" "$work/err" || fail "seek: unwritable SVG path not named"

# --- nothing written unless asked ------------------------------------------------------------
expect_empty_dir "$A" plan --goal 2,1,1.57
expect_empty_dir "$A" plan --goal 2,1,1.57 --train 3
expect_empty_dir "$A" seek --fast --quiet --source 4,3 --start 1,1

# --- the README's and --help's examples of plan and seek run ---------------------------------
expect 0 "$A" plan --goal 2,1,1.57 --svg path.svg --csv path.csv
[ -s path.svg ] && [ -s path.csv ] || fail "README plan example wrote no files"
head -1 path.csv | grep -q "^t_s,x_m,y_m" || fail "plan CSV header"
expect 0 "$A" seek --fast --source 4,3 --start 1,1
grep -q "seek arrived" "$work/out" || fail "README seek example did not arrive"
expect 0 "$A" plan --start 0,0,0 --goal 1,0.4,0.8 --goal 2,1.2,0.4 --goal 3,1.2,0 --train 4 \
  --svg p.svg
expect 0 "$A" plan --goal 3,0,0 --obstacle '1,-0.5;2,-0.5;2,0.5;1,0.5' --clearance 0.2
expect 0 "$A" seek --fast --source 1.5,4.5 --start 6.5,1.5,1.2 --csv run.csv --svg run.svg
[ -s run.csv ] && [ -s run.svg ] || fail "seek help example wrote no files"
# the README's own usage lines for plan and seek, as written there (comment cut off)
n_readme=0
while IFS= read -r line; do
  cmdline=${line%%#*}
  read -r -a words <<<"$cmdline"
  [ "${words[0]:-}" = argonaut ] || continue
  n_readme=$((n_readme + 1))
  expect 0 "$A" "${words[@]:1}"
done < <(grep -E '^ +argonaut (plan|seek) ' "$README")
[ "$n_readme" -ge 2 ] || fail "found $n_readme plan/seek lines in $README (want >= 2)"

# --- help and parsing agree on --start ---------------------------------------------------------
"$A" seek --help >"$work/out" 2>&1
grep -q -- "--start X,Y\[,HEADING\] " "$work/out" || fail "seek --help does not show --start X,Y[,HEADING]"
grep -q "FLOAT x 2" "$work/out" && fail "seek --help still says FLOAT x 2"
expect 0 "$A" seek --fast --quiet --source 4,3 --start 1,1,0.5
expect 0 "$A" seek --fast --quiet --source 4,3 --start 1,1

# --- property: random options inside and outside their ranges give 0, 1 or 2, never a signal --
hostile=(0 -1 nan -nan inf -inf 1e9 -1e9 1e-300 1e308 1000 1001 x "" 1,2)
benign=(0.3 0.5 1 1.5 2 2.5 4)
# a benign value 5 times in 6 (so that many cases get past the checks), else a hostile one
pick() {
  if [ $((RANDOM % 6)) -ne 0 ]; then echo "${benign[RANDOM % ${#benign[@]}]}"
  else echo "${hostile[RANDOM % ${#hostile[@]}]}"; fi
}
RANDOM=9  # fixed: the same cases on every run
for i in $(seq 1 40); do
  args=(plan --goal "$(pick),$(pick),$(pick)")
  for opt in --cruise --radius --half-track --wmax --clearance --train --hinge-c --hinge-d; do
    [ $((RANDOM % 3)) -eq 0 ] && args+=("$opt" "$(pick)")
  done
  [ $((RANDOM % 3)) -eq 0 ] && args+=(--obstacle "$(pick),$(pick);$(pick),$(pick);1,1")
  [ $((RANDOM % 4)) -eq 0 ] && args+=(--start "$(pick),$(pick),$(pick)")
  (cd "$work" && timeout 60 "$A" "${args[@]}" >/dev/null 2>&1)
  rc=$?
  [ "$rc" -le 2 ] || fail "exit $rc: argonaut ${args[*]}"
done
for i in $(seq 1 12); do
  args=(seek --fast --quiet)
  for opt in --max-time --period --stop --snr --noise-deg --rt60 --seed; do
    [ $((RANDOM % 3)) -eq 0 ] && args+=("$opt" "$(pick)")
  done
  [ $((RANDOM % 2)) -eq 0 ] && args+=(--start "$(pick),$(pick)")
  [ $((RANDOM % 2)) -eq 0 ] && args+=(--source "$(pick),$(pick)")
  (cd "$work" && timeout 60 "$A" "${args[@]}" >/dev/null 2>&1)
  rc=$?
  [ "$rc" -le 2 ] || fail "exit $rc: argonaut ${args[*]}"
done

if [ "$failures" -ne 0 ]; then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "cli plan/seek: all checks passed"
