import numpy as np
import pytest

from argonaut import audio


def test_write_read_round_trip(tmp_path, rng):
    x = rng.uniform(-0.9, 0.9, (2, 4800)).astype(np.float32)
    path = str(tmp_path / "a.wav")
    audio.write(path, x, 48000, format="float_32")
    y, rate = audio.read(path)
    assert rate == 48000 and y.shape == (2, 4800) and y.dtype == np.float32
    np.testing.assert_array_equal(y, x)
    audio.write(str(tmp_path / "b.flac"), x[0], 16000)  # pcm_16 FLAC, mono
    z, rate = audio.read(str(tmp_path / "b.flac"))
    assert rate == 16000 and z.shape == (1, 4800)
    assert np.max(np.abs(z[0] - x[0])) <= 1.0 / 32768


def test_file_errors_name_the_file(tmp_path):
    with pytest.raises(audio.FileError, match="missing.wav"):
        audio.read(str(tmp_path / "missing.wav"))
    assert issubclass(audio.FileError, RuntimeError)
    with pytest.raises(audio.FileError):
        audio.write(str(tmp_path / "x.mp3"), np.zeros(10, dtype=np.float32), 8000)
    with pytest.raises(ValueError, match="format"):
        audio.write(str(tmp_path / "x.wav"), np.zeros(10, dtype=np.float32), 8000, format="pcm_7")


def test_resample_keeps_time(rng):
    t = np.arange(48000) / 48000.0
    x = np.sin(2 * np.pi * 440 * t).astype(np.float32)
    y = audio.resample(x, 48000, 16000)
    assert y.ndim == 1 and abs(y.size - 16000) <= 2
    ref = np.sin(2 * np.pi * 440 * np.arange(y.size) / 16000.0)
    assert np.max(np.abs(y[100:-100] - ref[100:-100])) < 1e-3
    two = audio.resample(np.stack([x, x]), 48000, 24000)
    assert two.shape[0] == 2
    with pytest.raises(ValueError, match="rate_out_hz"):
        audio.resample(x, 48000, -1)


def test_room_impulse_responses_and_render():
    room = audio.ShoeboxRoom(audio.RoomConfig(size_m=(6, 5, 3), rt60_s=0.3))
    assert 0 < room.reflection_coefficient < 1
    mics = [(3, 2.5, 1), (3.1, 2.5, 1)]
    irs = room.impulse_responses((1, 1, 1), mics, 16000)
    assert irs.shape[0] == 2
    direct = np.linalg.norm(np.subtract((1, 1, 1), mics[0])) / 343.0 * 16000  # samples
    free = audio.ShoeboxRoom(audio.RoomConfig(rt60_s=0)).impulse_responses((1, 1, 1), mics, 16000)
    assert abs(int(np.argmax(np.abs(free[0]))) - direct) <= 1
    # In the room the direct path is the first peak (later ones, where images coincide, can be
    # higher).
    assert abs(int(np.argmax(np.abs(irs[0][:int(direct) + 20]))) - direct) <= 1
    y = room.render(np.ones(100, dtype=np.float32), 16000, (1, 1, 1), mics)
    assert y.shape[0] == 2 and y.shape[1] > 100
    with pytest.raises(ValueError):
        audio.ShoeboxRoom(audio.RoomConfig(size_m=(0, 5, 3)))
    with pytest.raises(ValueError, match="source"):
        room.impulse_responses((1, float("nan"), 1), mics, 16000)
    with pytest.raises(ValueError, match="emitters"):
        audio.simulate([], mics)
