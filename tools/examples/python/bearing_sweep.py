#!/usr/bin/env python3
"""A bearing sweep: a sender 2 m from a 4-microphone square array in a shoebox room, at
azimuths all round; each message goes through the hearing pipeline (decode, then the bearing
over exactly the frame's span and tones). Plots estimated against true azimuth to a PNG.

    bearing_sweep.py sweep.png [--step 30]
"""
import argparse
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from argonaut import audio, direction, hearing, phonemes  # noqa: E402

RATE = 48000.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("png")
    ap.add_argument("--step", type=float, default=30.0, help="degrees between azimuths")
    args = ap.parse_args()
    geo = direction.ArrayGeometry.square(0.15)
    centre = np.array([3.7, 2.9, 1.2])
    mics = [tuple(centre + m) for m in geo.mics]
    room = audio.RoomConfig(size_m=(8, 6, 3), rt60_s=0.2)
    message = phonemes.synthesize("ping", rate_hz=RATE, src=1)
    truth, found = [], []
    for az_deg in np.arange(-180 + args.step, 180 + 1e-9, args.step):
        az = math.radians(az_deg)
        src = tuple(centre + [2 * math.cos(az), 2 * math.sin(az), 0.3])
        x = audio.simulate([audio.Emitter(message, RATE, src)], mics, room=room, rate_hz=RATE,
                           lead_in_s=0.2, lead_out_s=0.2, snr_db=20, seed=int(az_deg) + 400)
        pipe = hearing.HearingPipeline("default", RATE, geo)
        heard = pipe.push(x) + pipe.flush()
        bearings = [h.bearing for h in heard if h.bearing is not None]
        if not bearings:
            print(f"{az_deg:7.1f} deg: not located")
            continue
        est = math.degrees(bearings[0].azimuth_array_rad)
        err = (est - az_deg + 180) % 360 - 180
        print(f"{az_deg:7.1f} deg: {est:7.1f} deg (error {err:+.1f}, confidence {bearings[0].confidence:.2f})")
        truth.append(az_deg)
        found.append(az_deg + err)
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot([-180, 180], [-180, 180], color="0.8", label="truth")
    ax.plot(truth, found, "o", label="hearing pipeline")
    ax.set_xlabel("true azimuth (deg)")
    ax.set_ylabel("estimated azimuth (deg)")
    ax.set_title("Bearing sweep: 4-mic square, RT60 0.2 s, 20 dB")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.png, dpi=80)
    print(f"wrote {args.png}: {len(truth)} bearings")
    return 0 if truth else 1


if __name__ == "__main__":
    sys.exit(main())
