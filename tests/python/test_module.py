# The module as a whole: submodules import, the stubs match the module (mypy's stubtest), memory
# stays flat over many calls.
import os
import shutil
import subprocess
import sys

import numpy as np

import argonaut
from argonaut import direction, motion, phonemes
from conftest import env_path


def test_submodules_import_by_name():
    import argonaut.audio
    import argonaut.hearing  # noqa: F401

    for name in ("audio", "phonemes", "direction", "motion", "hearing"):
        assert getattr(argonaut, name).__doc__
    assert phonemes.synthesize.__doc__ and "GIL" in phonemes.decode.__doc__


def test_stubs_match_the_module(tmp_path):
    stubs = tmp_path / "stubs" / "argonaut"
    shutil.copytree(os.path.join(env_path("ARGONAUT_PY_STUBS"), "argonaut"), stubs)
    env = dict(os.environ, MYPYPATH=str(stubs.parent))
    r = subprocess.run([sys.executable, "-m", "mypy.stubtest", "argonaut",
                        "--mypy-config-file", os.devnull],
                       env=env, cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_rss_grows_at_most_5_mb_over_10000_calls():
    rx = phonemes.Receiver("default", 48000)
    geo = direction.ArrayGeometry.pair(0.1)
    loc = direction.Locator(geo, 48000)
    g = motion.DriveGeometry()
    seg = motion.Segment.line(g, (0, 0, 0), 1.0, 0.5)
    block = np.random.default_rng(1).normal(0, 0.1, 256).astype(np.float32)
    two = np.stack([block, block])
    bad = np.zeros(4, dtype=np.int8)

    def calls(n):
        for i in range(n):
            rx.push(block)
            loc.push(two)
            seg.at(0.001 * (i % 1000))
            try:
                rx.push(bad)
            except TypeError:
                pass
        phonemes.decode(block, 48000)

    calls(1000)  # warm-up: first-use allocations, pybind11's type caches
    before = rss_bytes()
    calls(10000)
    grown = rss_bytes() - before
    assert grown <= 5 * 1024 * 1024, f"RSS grew {grown / 1e6:.1f} MB"


def test_examples_type_check_against_the_stubs(tmp_path):
    # What an editor's type checker sees: the examples use the module through its stubs only.
    stubs = tmp_path / "stubs" / "argonaut"
    shutil.copytree(os.path.join(env_path("ARGONAUT_PY_STUBS"), "argonaut"), stubs)
    examples = env_path("ARGONAUT_PY_EXAMPLES")
    files = sorted(os.path.join(examples, f) for f in os.listdir(examples) if f.endswith(".py"))
    env = dict(os.environ, MYPYPATH=str(stubs.parent))
    env.pop("PYTHONPATH")  # the stubs, not the compiled module
    r = subprocess.run([sys.executable, "-m", "mypy", "--ignore-missing-imports",
                        "--cache-dir", str(tmp_path / "cache"), "--config-file", os.devnull,
                        *files], env=env, cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_cmake_install_puts_the_module_where_debians_python_finds_it(tmp_path):
    # `cmake --install` of the build tree (needs the whole build, as tools/test.sh makes it):
    # the module and its stubs land in <prefix>/lib/python3.X/dist-packages, the folder Debian's
    # python3 searches for the prefix /usr/local.
    prefix = tmp_path / "prefix"
    r = subprocess.run([env_path("ARGONAUT_PY_CMAKE"), "--install", env_path("ARGONAUT_PY_BUILD"),
                        "--prefix", str(prefix)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    site = prefix / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "dist-packages"
    assert (site / "argonaut-stubs" / "phonemes.pyi").is_file()
    env = dict(os.environ, PYTHONPATH=str(site))
    code = "import argonaut, sys; from argonaut import phonemes; " \
           "print(argonaut.__file__); print(phonemes.decode(phonemes.synthesize('x'), 48000)[0].text)"
    r = subprocess.run(["/usr/bin/python3", "-c", code], env=env, cwd=tmp_path,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    where, text = r.stdout.split()
    assert where.startswith(str(site)) and text == "x"
    if str(site).replace(str(prefix), "/usr/local") not in sys.path:
        raise AssertionError("Debian's python3 does not search /usr/local/lib/python3.X/dist-packages")
