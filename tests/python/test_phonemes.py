import numpy as np
import pytest

from argonaut import phonemes


def frames_key(frames):
    return [(f.ok, f.src, f.dst, f.bytes, f.first_frame, f.end_frame) for f in frames]


@pytest.mark.parametrize("rate", [16000.0, 22050.0, 44100.0, 48000.0])
def test_round_trip_at_several_rates(rate):
    text = "hello robot 42"
    x = phonemes.synthesize(text, rate_hz=rate, src=3, dst=7)
    assert x.dtype == np.float32 and x.ndim == 1
    assert np.max(np.abs(x)) <= phonemes.profile("default").amplitude + 1e-6
    frames = phonemes.decode(x, rate)
    assert [(f.ok, f.text, f.src, f.dst) for f in frames] == [(True, text, 3, 7)]
    assert frames[0].sample_rate_hz == rate
    assert frames[0].start_s == pytest.approx(0.0, abs=0.01)
    assert frames[0].end_s == pytest.approx(len(x) / rate, abs=0.02)


@pytest.mark.parametrize("name,text", [("robust", "slow and sure"), ("default@2", "band 2"),
                                       ("letters", "HELLO")])
def test_round_trip_other_profiles(name, text):
    x = phonemes.synthesize(text, profile=name, rate_hz=48000)
    frames = phonemes.decode(x, 48000, profile=name)
    assert [(f.ok, f.text) for f in frames] == [(True, text)]


def test_long_text_is_cut_into_frames_and_bytes_are_exact():
    text = "ü" * 10 + "x" * 100  # longer than one frame, UTF-8 multi-byte letters
    x = phonemes.synthesize(text, rate_hz=16000, message_id=9)
    frames = phonemes.decode(x, 16000)
    assert len(frames) >= 2 and all(f.ok for f in frames)
    assert all(f.segment["message_id"] == 9 for f in frames)
    assert b"".join(f.bytes for f in frames) == text.encode()


def scene(rng, rate=48000.0):
    a = phonemes.synthesize("first one", rate_hz=rate, src=1)
    b = phonemes.synthesize("second, later", rate_hz=rate, src=2, dst=5)
    gap = np.zeros(int(0.3 * rate), dtype=np.float32)
    x = np.concatenate([gap, a, gap, b, gap])
    return (x + rng.normal(0, 0.01, x.size)).astype(np.float32)


def test_random_block_sizes_give_the_frames_of_one_shot_decoding(rng):
    x = scene(rng)
    expected = phonemes.decode(x, 48000)
    assert [f.text for f in expected] == ["first one", "second, later"]
    for trial in range(3):
        rx = phonemes.Receiver("default", 48000)
        got = []
        at = 0
        while at < x.size:
            n = int(rng.integers(0, 5000))  # 0 included: an empty block is allowed
            got += rx.push(x[at:at + n])
            at += n
        got += rx.flush()
        assert frames_key(got) == frames_key(expected), trial
        assert rx.samples_pushed == x.size
        assert rx.counters["frames_ok"] == 2


def test_float64_and_strided_and_multichannel_inputs_match(rng):
    x = scene(rng)
    expected = frames_key(phonemes.decode(x, 48000))
    assert frames_key(phonemes.decode(x.astype(np.float64), 48000)) == expected
    two = np.stack([np.zeros_like(x), x])
    assert frames_key(phonemes.decode(two, 48000, channel=1)) == expected
    fortran = np.asfortranarray(two)  # rows not contiguous: converted, same result
    assert frames_key(phonemes.decode(fortran, 48000, channel=1)) == expected
    rx = phonemes.Receiver("default", 48000, channel=1)
    got = rx.push(two) + rx.flush()
    assert frames_key(got) == expected


def test_profiles_and_alphabets():
    names = phonemes.profile_names()
    assert "default" in names and "robust" in names
    p = phonemes.profile("default")
    assert p.mode == "coded" and p.band_low_hz < p.band_high_hz
    assert phonemes.airtime_s("default", 10) > 0
    latin = phonemes.builtin_alphabet("latin")
    assert latin.decode(latin.encode("Hi")) == "Hi"
    assert "russian" in phonemes.builtin_alphabet_names()
    assert phonemes.alphabet_of("letters:russian").name == "russian"


def test_bad_arguments_raise_clear_exceptions():
    x = phonemes.synthesize("x", rate_hz=16000)
    with pytest.raises(TypeError, match="float32 or float64.*int16"):
        phonemes.decode(np.zeros(100, dtype=np.int16), 16000)
    with pytest.raises(TypeError, match="complex"):
        phonemes.decode(np.zeros(100, dtype=np.complex64), 16000)
    with pytest.raises(ValueError, match="3 dimensions"):
        phonemes.decode(np.zeros((1, 1, 100), dtype=np.float32), 16000)
    with pytest.raises(ValueError, match="no samples"):
        phonemes.decode(np.zeros(0, dtype=np.float32), 16000)
    with pytest.raises(ValueError, match="0 channels"):
        phonemes.decode(np.zeros((0, 10), dtype=np.float32), 16000)
    bad = x.copy()
    bad[17] = np.nan
    with pytest.raises(ValueError, match="sample 17 of channel 0 is NaN"):
        phonemes.decode(bad, 16000)
    with pytest.raises(ValueError, match="NaN or infinite"):
        phonemes.Receiver("default", 16000).push(np.array([0.0, np.inf]))
    with pytest.raises(ValueError, match="unknown profile 'nope'"):
        phonemes.synthesize("x", profile="nope")
    with pytest.raises(ValueError, match="sample rate"):
        phonemes.decode(x, 0)
    with pytest.raises(ValueError, match="sample rate"):
        phonemes.Receiver("default", float("nan"))
    with pytest.raises(ValueError):  # the band does not fit below Nyquist
        phonemes.synthesize("x", rate_hz=4000)
    with pytest.raises(ValueError, match="addresses"):
        phonemes.synthesize("x", src=256)
    with pytest.raises(ValueError):  # too long for 255 frames
        phonemes.synthesize("x" * 100000)
    with pytest.raises(ValueError):  # not in the letters alphabet
        phonemes.synthesize("~\u2603", profile="letters")
    with pytest.raises(ValueError, match="listens to channel 1"):
        phonemes.Receiver("default", 16000, channel=1).push(np.zeros(10, dtype=np.float32))
    with pytest.raises(TypeError, match="profile"):
        phonemes.decode(x, 16000, profile=3)
