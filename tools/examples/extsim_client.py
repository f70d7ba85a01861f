#!/usr/bin/env python3
"""A complete external simulator for argonaut's robot stack (docs/EXTSIM.md), in plain Python.

The scene: a free-field floor with robot A calling from a fixed point (it plays a WAV made by
`argonaut say`, every --period seconds) and robot B, whose stack is argonaut, starting at a pose.
Each step renders A's call at B's microphones (delay and 1/r spreading, linear-interpolated
fractional delays, white noise), sends it with B's wheel encoders, and integrates the wheel
set-points of the reply into B's pose (differential drive). The simulator owns the clock.

    argonaut say --out call.wav --from 1 --to 2 "B, come to me"
    python3 tools/examples/extsim_client.py --argonaut build/release/tools/argonaut/argonaut \
        --config tools/examples/robot-extsim.json --call call.wav --seconds 30

Prints one JSON line per event the stack published, and a final summary line:
{"summary": true, "distance_m": ..., "bearings": N, "messages": N, ...}. Exit 0 when the session
ended cleanly (goodbye received), 1 on a protocol error.
"""
import argparse
import json
import math
import random
import struct
import subprocess
import sys
import wave

MAGIC = 0x4D495341
HEADER = struct.Struct("<IBBHI")
SPEED_OF_SOUND_M_S = 343.0
SUBJECT_BEARING = 0x0201
SUBJECT_HEARD = 0x0202


def send(stream, kind, payload):
    stream.write(HEADER.pack(MAGIC, kind, 1, 0, len(payload)) + payload)
    stream.flush()


def read_exact(stream, n):
    data = b""
    while len(data) < n:
        chunk = stream.read(n - len(data))
        if not chunk:
            raise EOFError("the stack closed the stream")
        data += chunk
    return data


def receive(stream):
    magic, kind, version, reserved, length = HEADER.unpack(read_exact(stream, HEADER.size))
    if magic != MAGIC or version != 1 or reserved != 0:
        raise ValueError("not an extsim stream")
    return kind, read_exact(stream, length)


def read_wav_mono(path):
    with wave.open(path, "rb") as w:
        if w.getsampwidth() != 2:
            raise ValueError(path + ": 16-bit PCM expected (argonaut say writes it)")
        frames = w.readframes(w.getnframes())
        channels = w.getnchannels()
        samples = struct.unpack("<%dh" % (len(frames) // 2), frames)
        return w.getframerate(), [s / 32768.0 for s in samples[::channels]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--argonaut", default="argonaut", help="the argonaut binary")
    ap.add_argument("--config", required=True, help="robot.json of robot B")
    ap.add_argument("--call", required=True, help="A's call, a mono WAV from `argonaut say`")
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated time")
    ap.add_argument("--period", type=float, default=3.0, help="A calls every this many seconds")
    ap.add_argument("--caller", type=float, nargs=2, default=[1.5, 4.5], help="A's x y, m")
    ap.add_argument("--start", type=float, nargs=3, default=[5.5, 2.0, 1.2],
                    help="B's x y heading (m, m, rad)")
    ap.add_argument("--noise", type=float, default=0.003, help="white noise RMS, full scale")
    ap.add_argument("--block", type=int, default=960, help="frames per step")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    rate, call = read_wav_mono(args.call)
    stack = subprocess.Popen([args.argonaut, "robot", "-c", args.config, "--extsim", "-"],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    out, inp = stack.stdin, stack.stdout
    rng = random.Random(args.seed)
    # channels 0: "as many as the robot has"; the welcome lists the microphones.
    send(out, 0x01, struct.pack("<dHd", float(rate), 0, 0.0))
    kind, payload = receive(inp)
    if kind == 0xFF:
        code, n = struct.unpack_from("<HH", payload)
        print("stack refused hello: %d %s" % (code, payload[4:4 + n].decode()), file=sys.stderr)
        return 1
    _, period_s, wheel_r, axle, n_mics, name_len = struct.unpack_from("<ddddHB", payload)
    mics = [struct.unpack_from("<3f", payload, 35 + 12 * i) for i in range(n_mics)]

    x, y, heading = args.start
    left_rad = right_rad = 0.0
    w_left = w_right = 0.0
    frame = 0
    bearings = messages = 0
    total = int(args.seconds * rate)
    call_every = int(args.period * rate)
    ax, ay = args.caller
    while frame < total:
        n = min(args.block, total - frame)
        # Render: B moves little within a block, so its pose at the block start is used.
        chans = []
        for (mx, my, _mz) in mics:
            wx = x + mx * math.cos(heading) - my * math.sin(heading)
            wy = y + mx * math.sin(heading) + my * math.cos(heading)
            d = max(0.05, math.hypot(ax - wx, ay - wy))
            delay = d / SPEED_OF_SOUND_M_S * rate
            gain = 1.0 / d
            block = []
            for i in range(n):
                t = (frame + i) % call_every - delay  # A calls at t = 0, period, 2 period, ...
                k = int(math.floor(t))
                s = 0.0
                if 0 <= k < len(call) - 1:
                    frac = t - k
                    s = gain * ((1 - frac) * call[k] + frac * call[k + 1])
                block.append(s + rng.gauss(0.0, args.noise))
            chans.append(block)
        samples = [v for ch in chans for v in ch]
        send(out, 0x02, struct.pack("<dqIHdd", frame / rate, frame, n, len(mics), left_rad, right_rad)
             + struct.pack("<%df" % len(samples), *samples))
        kind, payload = receive(inp)
        if kind == 0xFF:
            code, m = struct.unpack_from("<HH", payload)
            print("stack error %d: %s" % (code, payload[4:4 + m].decode()), file=sys.stderr)
            return 1
        t_end, w_left, w_right, flags, status, count = struct.unpack_from("<dddBHH", payload)
        at = 29
        for _ in range(count):
            subject, length = struct.unpack_from("<HH", payload, at)
            body = payload[at + 4:at + 4 + length]
            at += 4 + length
            event = {"t_s": round(t_end, 3), "subject": subject, "bytes": length}
            if subject == SUBJECT_BEARING and length == 44:
                event["azimuth_robot_deg"] = round(math.degrees(struct.unpack_from("<f", body, 32)[0]), 2)
                event["confidence"] = round(struct.unpack_from("<f", body, 36)[0], 3)
                bearings += 1
            elif subject == SUBJECT_HEARD:
                messages += 1
            print(json.dumps(event), flush=True)
        # Integrate the wheels over the block (kinematics, eq. (1) of the paper).
        dt = n / rate
        v = wheel_r * (w_left + w_right) / 2
        omega = wheel_r * (w_right - w_left) / axle
        x += v * math.cos(heading + omega * dt / 2) * dt
        y += v * math.sin(heading + omega * dt / 2) * dt
        heading += omega * dt
        left_rad += w_left * dt
        right_rad += w_right * dt
        frame += n
    send(out, 0x04, b"")
    kind, payload = receive(inp)
    ok = kind == 0x84
    stack.stdin.close()
    rc = stack.wait(timeout=30)
    print(json.dumps({"summary": True, "distance_m": round(math.hypot(ax - x, ay - y), 3),
                      "x_m": round(x, 3), "y_m": round(y, 3), "bearings": bearings,
                      "messages": messages, "goodbye": ok, "stack_exit": rc}))
    return 0 if ok and rc == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
