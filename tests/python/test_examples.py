# Every example in tools/examples/python runs, and says what it should.
import os
import subprocess
import sys

from argonaut import audio, phonemes
from conftest import env_path


def run(name, *args, cwd):
    path = os.path.join(env_path("ARGONAUT_PY_EXAMPLES"), name)
    r = subprocess.run([sys.executable, path, *args], cwd=cwd, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def is_png(path):
    with open(path, "rb") as f:
        return f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_decode_wav(tmp_path):
    wav = str(tmp_path / "m.wav")
    audio.write(wav, phonemes.synthesize("from a file", rate_hz=44100, src=9), 44100)
    out = run("decode_wav.py", wav, cwd=tmp_path)
    assert "'from a file'" in out and "9 ->" in out and "1 frame(s)" in out
    r = subprocess.run([sys.executable, os.path.join(env_path("ARGONAUT_PY_EXAMPLES"),
                                                     "decode_wav.py"), str(tmp_path / "no.wav")],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "no.wav" in r.stderr


def test_bearing_sweep(tmp_path):
    out = run("bearing_sweep.py", "sweep.png", "--step", "60", cwd=tmp_path)
    assert "6 bearings" in out and is_png(tmp_path / "sweep.png")


def test_planned_path(tmp_path):
    out = run("planned_path.py", "path.png", cwd=tmp_path)
    assert "segments" in out and is_png(tmp_path / "path.png")


def test_room_scene(tmp_path):
    out = run("room_scene.py", "scene.wav", cwd=tmp_path)
    assert "'robot 2 here'" in out and "'robot 5 here'" in out
    assert os.path.getsize(tmp_path / "scene.wav") > 100000
