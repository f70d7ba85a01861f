#!/usr/bin/env python3
"""Decodes the phoneme messages in a WAV/FLAC file (channel 0), one line per frame.

    decode_wav.py message.wav [--profile default]
    argonaut say "hello" --out message.wav && decode_wav.py message.wav
"""
import argparse
import sys

from argonaut import audio, phonemes


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("file")
    ap.add_argument("--profile", default="default")
    args = ap.parse_args()
    try:
        signal, rate = audio.read(args.file)
        frames = phonemes.decode(signal, rate, profile=args.profile)
    except (RuntimeError, ValueError) as e:
        print(f"decode_wav: {e}", file=sys.stderr)
        return 1
    for f in frames:
        state = "ok" if f.ok else "damaged"
        print(f"{f.start_s:8.3f} s  {f.src:3d} -> {f.dst:3d}  {state:7s}  snr {f.snr_db:5.1f} dB  {f.text!r}")
    print(f"{len(frames)} frame(s) in {signal.shape[1] / rate:.2f} s of audio at {rate:g} Hz")
    return 0


if __name__ == "__main__":
    sys.exit(main())
