#!/usr/bin/env python3
"""Makes a test scene with argonaut's room simulator (no pyroomacoustics needed): two robots
talk in a 7 x 5 x 3 m room, one after the other, to a 6-microphone circular array. Writes the
scene to a WAV, then finds both senders: decoding and bearing through the hearing pipeline,
and a broadband SRP-PHAT estimate over the whole clip for comparison.

    room_scene.py scene.wav
"""
import argparse
import math
import sys

import numpy as np

from argonaut import audio, direction, hearing, phonemes

RATE = 48000.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("wav")
    args = ap.parse_args()
    geo = direction.ArrayGeometry.circle(6, 0.08)
    centre = np.array([3.0, 2.4, 1.0])
    mics = [tuple(centre + m) for m in geo.mics]
    senders = {2: 40.0, 5: -110.0}  # address: azimuth (deg, array frame)
    emitters = []
    start_s = 0.0
    for addr, az_deg in senders.items():
        az = math.radians(az_deg)
        pos = tuple(centre + [1.8 * math.cos(az), 1.8 * math.sin(az), 0.2])
        msg = phonemes.synthesize(f"robot {addr} here", rate_hz=RATE, src=addr)
        emitters.append(audio.Emitter(msg, RATE, pos, start_s=start_s))
        start_s += msg.size / RATE + 0.5  # the next robot waits for the reverberation to die
    room = audio.RoomConfig(size_m=(7, 5, 3), rt60_s=0.25)
    x = audio.simulate(emitters, mics, room=room, rate_hz=RATE, snr_db=25, seed=3)
    audio.write(args.wav, x, RATE, format="float_32")
    print(f"wrote {args.wav}: {x.shape[0]} channels, {x.shape[1] / RATE:.2f} s")

    scene, rate = audio.read(args.wav)
    pipe = hearing.HearingPipeline("default", rate, geo)
    heard = pipe.push(scene) + pipe.flush()
    worst = 0.0
    for h in heard:
        b = h.bearing
        if b is None:
            print(f"{h.frame.text!r}: no bearing")
            return 1
        truth = senders[h.frame.src]
        est = math.degrees(b.azimuth_array_rad)
        err = abs((est - truth + 180) % 360 - 180)
        worst = max(worst, err)
        print(f"{h.frame.start_s:6.2f} s from {h.frame.src}: {h.frame.text!r} at {est:7.1f} deg "
              f"(true {truth:.0f}, error {err:.1f})")
    doas = direction.locate(scene, geo, rate, max_sources=2)
    print("whole clip, SRP-PHAT:", ", ".join(f"{math.degrees(d.azimuth_rad):.1f} deg" for d in doas))
    if len(heard) != len(senders):
        print(f"room_scene: heard {len(heard)} of {len(senders)} messages", file=sys.stderr)
        return 1
    return 0 if worst < 10 else 1


if __name__ == "__main__":
    sys.exit(main())
