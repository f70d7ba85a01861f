#!/usr/bin/env python3
"""`argonaut robot --extsim -` end to end (docs/EXTSIM.md): the example simulator steps the stack
through a scene and B moves toward A on the bearings it hears; a hostile or out-of-order stream
gets one error message naming the fault and exit 1; a hung-up simulator gives exit 1.

    extsim_cli_test.py ARGONAUT SOURCE_DIR
"""
import json
import os
import struct
import subprocess
import sys
import tempfile

MAGIC = 0x4D495341
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def msg(kind, payload):
    return struct.pack("<IBBHI", MAGIC, kind, 1, 0, len(payload)) + payload


def stack(argonaut, config, data):
    p = subprocess.run([argonaut, "robot", "-c", config, "--extsim", "-"], input=data,
                       capture_output=True, timeout=60)
    return p.returncode, p.stdout, p.stderr.decode(errors="replace")


def first_message(out):
    if len(out) < 12:
        return None, b""
    magic, kind, version, reserved, length = struct.unpack_from("<IBBHI", out)
    return (kind if magic == MAGIC else None), out[12:12 + length]


def main():
    argonaut, source = sys.argv[1], sys.argv[2]
    work = tempfile.mkdtemp(prefix="argonaut_extsim.")
    config = os.path.join(work, "robot.json")
    with open(config, "w") as f:
        f.write(subprocess.run([argonaut, "robot", "--print-example", "sim"], check=True,
                               capture_output=True, text=True).stdout)
    call = os.path.join(work, "call.wav")
    subprocess.run([argonaut, "say", "--out", call, "--from", "1", "--to", "2", "B, come to me"],
                   check=True, capture_output=True)

    # The example simulator: 20 s of a scene, A calling every 3 s (7 calls) from 4.74 m.
    p = subprocess.run([sys.executable, os.path.join(source, "tools/examples/extsim_client.py"),
                        "--argonaut", argonaut, "--config", config, "--call", call,
                        "--seconds", "20"], capture_output=True, text=True, timeout=300)
    lines = [json.loads(l) for l in p.stdout.splitlines() if l.startswith("{")]
    summary = lines[-1] if lines and lines[-1].get("summary") else {}
    check(p.returncode == 0 and summary.get("goodbye") and summary.get("stack_exit") == 0,
          "the example simulator's session ends with goodbye, exit 0 (rc %d)" % p.returncode)
    check(summary.get("messages", 0) >= 5, "B heard A's calls (%s of 7)" % summary.get("messages"))
    check(summary.get("bearings", 0) >= 5, "B located them (%s bearings)" % summary.get("bearings"))
    check(summary.get("distance_m", 99) < 3.0,
          "B drove toward A on them (4.74 m -> %s m)" % summary.get("distance_m"))
    subjects = {l["subject"] for l in lines if "subject" in l}
    check({0x0201, 0x0202, 0x0302, 0x0303} <= subjects,
          "replies carry bearings, heard messages, status and odometry (%s)" % sorted(subjects))

    hello = msg(0x01, struct.pack("<dHd", 48000.0, 0, 0.0))
    # Hostile or out-of-order input: one error message, then exit 1.
    for name, data, code in [
        ("garbage", b"GET / HTTP/1.1\r\n\r\n", 1),
        ("step before hello", msg(0x02, struct.pack("<dqIHdd", 0, 0, 1, 4, 0, 0) + bytes(16)), 6),
        ("wrong channel count", msg(0x01, struct.pack("<dHd", 48000.0, 3, 0.0)), 5),
        ("a gap in first_frame", hello + msg(0x02, struct.pack("<dqIHdd", 0, 480, 1, 4, 0, 0) + bytes(16)), 6),
        ("a NaN sample", hello + msg(0x02, struct.pack("<dqIHdd", 0, 0, 1, 4, 0, 0)
                                     + struct.pack("<4f", 0, float("nan"), 0, 0)), 5),
    ]:
        rc, out, err = stack(argonaut, config, data)
        kinds = []
        while len(out) >= 12:
            k, body = first_message(out)
            kinds.append((k, body))
            out = out[12 + len(body):]
        errors = [b for k, b in kinds if k == 0xFF]
        got = struct.unpack_from("<H", errors[0])[0] if errors else None
        check(rc == 1 and got == code and err.strip() != "",
              "%s: error code %s (want %d), exit %d, reason on stderr" % (name, got, code, rc))
    # The simulator hangs up after hello: exit 1, said on stderr.
    rc, out, err = stack(argonaut, config, hello)
    k, _ = first_message(out)
    check(k == 0x81 and rc == 1 and "closed" in err, "a hang-up mid-session: welcome, then exit 1")
    # A clean session with no steps: welcome, goodbye, exit 0.
    rc, out, err = stack(argonaut, config, hello + msg(0x04, b""))
    k, body = first_message(out)
    rest = out[12 + len(body):]
    k2, _ = first_message(rest)
    check(k == 0x81 and k2 == 0x84 and rc == 0, "hello, bye: welcome, goodbye, exit 0")
    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("all extsim checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
