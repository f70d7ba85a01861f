#!/usr/bin/env bash
# `argonaut listen` never prints a wrong text (issue 9's cases, end to end through real files
# cut and joined with sox): spliced, jammed and mixed multi-frame texts, the wrong alphabet or
# profile, binary payloads and control characters.
#   bash trust_cli_test.sh path/to/argonaut
set -uo pipefail
argonaut=${1:?usage: trust_cli_test.sh ARGONAUT}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
failures=0
passes=0
check() {  # check NAME CONDITION...
  local name=$1
  shift
  if "$@"; then
    passes=$((passes + 1))
  else
    echo "FAIL: $name" >&2
    failures=$((failures + 1))
  fi
}
# listen FILE [ARGS...]: sets out, err, code
listen() {
  local file=$1
  shift
  out=$("$argonaut" listen "$@" "$file" 2>err.txt)
  code=$?
  err=$(cat err.txt)
}

fox="The quick brown fox jumps over the lazy dog. "
text="$fox$fox$fox"
# One frame of a multi-frame text lasts as long as a single frame of 48 bytes (44 text bytes
# and the 4-byte segment header); frames are 1 s apart, so cuts fall in the silences.
"$argonaut" say --out a48.wav "$(printf 'x%.0s' $(seq 48))" 2>/dev/null
frame_s=$(soxi -D a48.wav)
at() { awk "BEGIN { print $1 }"; }
"$argonaut" say --gap 1 --message-id 11 --out g3.wav "$text" 2>/dev/null
"$argonaut" say --gap 1 --message-id 12 --out z3.wav "$(printf 'Z%.0s' $(seq 135))" 2>/dev/null

listen g3.wav
check "whole text is printed" test "$out" = "$text" -a "$code" = 0

# The second of four frames cut out.
sox g3.wav p1.wav trim 0 "$(at "$frame_s + 0.5")"
sox g3.wav p3.wav trim "$(at "2 * $frame_s + 1.5")"
sox p1.wav p3.wav cut.wav
listen cut.wav
check "cut: nothing on stdout" test -z "$out"
check "cut: exit 0" test "$code" = 0
check "cut: stderr names the missing frame" grep -q "frames 1,3,4 of 4 arrived, 2 missing" err.txt

# The second frame jammed by loud noise.
sox -n -r 48000 -c 1 -b 16 noise.wav synth "$(at "$frame_s + 1")" whitenoise vol 0.9
sox g3.wav p2.wav trim "$(at "2 * $frame_s + 1.5")"
sox p1.wav noise.wav p2.wav jam.wav
listen jam.wav
check "jam: nothing on stdout" test -z "$out"
check "jam: stderr says incomplete" grep -q "incomplete message" err.txt

# The first frame of one text joined to the last frames of another from the same sender.
sox z3.wav q3.wav trim "$(at "$frame_s + 0.5")"
sox p1.wav q3.wav mixed.wav
listen mixed.wav
check "mixed: nothing on stdout" test -z "$out"
check "mixed: two incomplete texts" test "$(grep -c "incomplete message" err.txt)" = 2
listen mixed.wav --json
check "mixed --json: only ok:false objects" test "$(grep -c '"ok":true' <<<"$out")" = 0

# Overlapping frames cannot be asked for.
"$argonaut" say --gap -1 --out neg.wav "$text" 2>/dev/null
check "say --gap -1 is a usage error" test $? = 2

# Letters heard with another alphabet, or letter frames with another profile.
"$argonaut" say --alphabet latin --out hello.wav HELLO 2>/dev/null
listen hello.wav --alphabet russian
check "latin heard as russian: nothing printed" test -z "$out"
check "latin heard as russian: damaged frame reported" grep -q "damaged frame" err.txt
"$argonaut" say --alphabet russian --out privet.wav "ПРИВЕТ" 2>/dev/null
listen privet.wav --profile letters --json
check "russian heard as latin: no ok object" test "$(grep -c '"ok":true' <<<"$out")" = 0
listen privet.wav --alphabet russian
check "russian heard as russian" test "$out" = "ПРИВЕТ"

# Binary payloads and control characters.
"$argonaut" say --out bin.wav "$(printf 'a\xffb')" 2>/dev/null
listen bin.wav
check "binary: escaped on one line" test "$out" = 'a\xffb'
check "binary: stderr says binary" grep -q "is binary" err.txt
listen bin.wav --json
check "binary --json: hex beside null text" grep -q '"binary":true' <<<"$out"
check "binary --json: hex" grep -q '"hex":"61ff62"' <<<"$out"
check "binary --json: no U+FFFD" test "$(grep -c $'\xef\xbf\xbd' <<<"$out")" = 0
"$argonaut" say --out nl.wav "$(printf 'one\ntwo\\three\tfour')" 2>/dev/null
listen nl.wav
check "newline, backslash and tab are escaped" test "$out" = 'one\ntwo\\three\tfour'
check "one line per message" test "$(printf '%s\n' "$out" | wc -l)" = 1
listen nl.wav --json
check "--json keeps the text exact" grep -qF '"text":"one\ntwo\\three\tfour"' <<<"$out"

echo "$passes passed, $failures failed"
[ "$failures" = 0 ]
