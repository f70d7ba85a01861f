#!/usr/bin/env python3
"""Writes the seed corpus of fuzz_extsim: one stream of every message type (docs/EXTSIM.md)."""
import os
import struct
import sys

MAGIC = 0x4D495341


def msg(kind, payload):
    return struct.pack("<IBBHI", MAGIC, kind, 1, 0, len(payload)) + payload


def main(out_dir):
    hello = msg(0x01, struct.pack("<dHd", 48000.0, 2, 0.0))
    samples = [0.5 * ((i % 7) - 3) / 3 for i in range(2 * 8)]
    step = msg(0x02, struct.pack("<dqIHdd", 0.0, 0, 8, 2, 0.0, 0.0) + struct.pack("<16f", *samples))
    estop = msg(0x03, struct.pack("<Bd", 1, 0.5))
    bye = msg(0x04, b"")
    welcome = msg(0x81, struct.pack("<ddddHB", 48000.0, 0.02, 0.05, 0.3, 2, 1)
                  + struct.pack("<6f", 0.1, 0.0, 0.0, -0.1, 0.0, 0.0) + b"B")
    reply = msg(0x82, struct.pack("<dddBHH", 0.01, 1.0, -1.0, 1, 0, 1) + struct.pack("<HH", 0x0201, 3) + b"abc")
    goodbye = msg(0x84, struct.pack("<QQQ", 1, 8, 1))
    error = msg(0xFF, struct.pack("<HH", 6, 5) + b"order")
    seeds = {"session.bin": hello + step + estop + step + bye,
             "stack.bin": welcome + reply + goodbye + error}
    os.makedirs(out_dir, exist_ok=True)
    for name, data in seeds.items():
        with open(os.path.join(out_dir, name), "wb") as f:
            f.write(b"\x05" + data)  # first byte: the fuzz target's piece size


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "fuzz_extsim"))
