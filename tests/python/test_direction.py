import json
import math

import numpy as np
import pytest

from argonaut import audio, direction, hearing, phonemes
from conftest import deg_err

RATE = 48000.0


def test_geometry_from_lists_json_and_file(tmp_path):
    g = direction.ArrayGeometry([(0.05, 0, 0), (0, 0.05, 0), (-0.05, 0, 0), (0, -0.05)])
    assert len(g) == 4 and g.mics.shape == (4, 3)
    assert g.aperture_m == pytest.approx(0.1)
    text = json.dumps({"mics": [[0, 0.1, 0], [0, -0.1, 0]], "mount": {"yaw_deg": 90}})
    pair = direction.ArrayGeometry.from_json(text)
    assert pair.is_linear and pair.mount.yaw_rad == pytest.approx(math.pi / 2)
    path = tmp_path / "array.json"
    path.write_text(g.to_json())
    again = direction.ArrayGeometry.from_json_file(str(path))
    np.testing.assert_allclose(again.mics, g.mics, atol=1e-9)
    from_array = direction.ArrayGeometry(np.array([[0.1, 0, 0], [0, 0.1, 0], [-0.1, 0, 0]]))
    assert len(from_array) == 3 and not from_array.is_linear
    with pytest.raises(ValueError, match="numbers"):
        direction.ArrayGeometry([("a", "b")])
    with pytest.raises(ValueError, match="2 to 16 microphones"):
        direction.ArrayGeometry([(0, 0, 0)])
    with pytest.raises(ValueError):
        direction.ArrayGeometry.from_json("{not json")
    with pytest.raises(ValueError, match="nope.json"):
        direction.ArrayGeometry.from_json_file(str(tmp_path / "nope.json"))


def placed(geometry, centre):
    return [tuple(np.add(m, centre)) for m in geometry.mics]


@pytest.mark.parametrize("az_deg", [10.0, 100.0, -120.0])
def test_free_field_bearing_within_the_cpp_tolerance(az_deg, rng):
    # As tests/direction/estimator_test.cpp SphericalWaveOneMetre: square 0.15 m, white noise
    # 1 m away, 0.2 m above: SRP-PHAT within 2 degrees.
    geo = direction.ArrayGeometry.square(0.15)
    centre = (3.0, 2.5, 1.0)
    az = math.radians(az_deg)
    src = (centre[0] + math.cos(az), centre[1] + math.sin(az), centre[2] + 0.2)
    noise = rng.normal(0, 0.1, 12000).astype(np.float32)
    x = audio.simulate([audio.Emitter(noise, RATE, src)], placed(geo, centre), rate_hz=RATE,
                       lead_in_s=0, lead_out_s=0)
    assert x.shape[0] == 4
    doas = direction.locate(x, geo, RATE, config=direction.EstimatorConfig())
    assert doas and deg_err(doas[0].azimuth_rad, az) < 2.0


def room_scene(az_deg, seed, text="where am I"):
    # As tests/direction/room_test.cpp (Cue confidence): square 0.15 m in an 8 x 6 x 3 m room,
    # RT60 0.2 s, the sender 2 m away and 0.3 m higher, 20 dB SNR.
    geo = direction.ArrayGeometry.square(0.15)
    centre = (3.7, 2.9, 1.2)
    az = math.radians(az_deg)
    src = (centre[0] + 2 * math.cos(az), centre[1] + 2 * math.sin(az), centre[2] + 0.3)
    msg = phonemes.synthesize(text, rate_hz=RATE, src=4)
    room = audio.RoomConfig(size_m=(8, 6, 3), rt60_s=0.2, seed=seed)
    x = audio.simulate([audio.Emitter(msg, RATE, src)], placed(geo, centre), room=room,
                       rate_hz=RATE, snr_db=20, seed=seed)
    return geo, x


@pytest.mark.parametrize("az_deg", [-150.0, 35.0, 100.0])
def test_senders_bearing_through_the_hearing_pipeline(az_deg, rng):
    geo, x = room_scene(az_deg, seed=300 + int(az_deg))
    pipe = hearing.HearingPipeline("default", RATE, geo)
    heard = []
    at = 0
    while at < x.shape[1]:
        n = int(rng.integers(64, 4096))
        heard += pipe.push(x[:, at:at + n])
        at += n
    heard += pipe.flush()
    assert [h.frame.text for h in heard] == ["where am I"]
    h = heard[0]
    assert h.for_us and h.located and h.bearing is not None
    assert h.bearing.track == 4  # the sender's address
    assert deg_err(h.bearing.azimuth_array_rad, math.radians(az_deg)) < 5.0  # room_test's bound


def test_streaming_locator_and_tracker(rng):
    geo = direction.ArrayGeometry.circle(6, 0.08)
    centre = (3.0, 2.5, 1.0)
    az = math.radians(60)
    src = (centre[0] + 1.5 * math.cos(az), centre[1] + 1.5 * math.sin(az), centre[2])
    noise = rng.normal(0, 0.1, int(RATE)).astype(np.float32)
    x = audio.simulate([audio.Emitter(noise, RATE, src)], placed(geo, centre), rate_hz=RATE,
                       lead_in_s=0, lead_out_s=0)
    loc = direction.Locator(geo, RATE, "SRP-PHAT", direction.EstimatorConfig())
    tracker = direction.Tracker(geo)
    events = []
    estimates = 0
    for at in range(0, x.shape[1], 1000):
        for e in loc.push(x[:, at:at + 1000]):
            estimates += 1
            events += tracker.update(e)
    assert estimates > 50 and len(events) > 40
    late = events[len(events) // 2:]
    assert all(deg_err(e.azimuth_robot_rad, az) < 2.0 for e in late)
    assert len({e.track for e in late}) == 1
    assert loc.spectrum.shape == (180,)
    with pytest.raises(ValueError, match="channel"):
        loc.push(x[:3, :100])


def test_locate_bad_arguments():
    geo = direction.ArrayGeometry.pair(0.1)
    with pytest.raises(ValueError, match="3 channels for an array of 2"):
        direction.locate(np.zeros((3, 2000), dtype=np.float32), geo, RATE)
    with pytest.raises(ValueError):
        direction.locate(np.zeros((2, 2000), dtype=np.float32), geo, RATE, estimator="nope")
    with pytest.raises(TypeError):
        direction.locate(np.zeros((2, 2000), dtype=np.int32), geo, RATE)
    with pytest.raises(ValueError, match="no samples"):
        direction.locate(np.zeros((2, 0), dtype=np.float32), geo, RATE)
    x = np.zeros((2, 2000))
    x[1, 5] = np.nan
    with pytest.raises(ValueError, match="sample 5 of channel 1"):
        direction.locate(x, geo, RATE)
    with pytest.raises(ValueError, match="addressed"):
        hearing.HearingPipeline("default", RATE, geo, locate="sometimes")
