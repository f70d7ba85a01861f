#!/usr/bin/env python3
"""End-to-end tests of the `argonaut` program (issue 9): its examples, its exit codes, its options.

    cli_test.py --argonaut BIN --source-dir DIR examples   every example in README.md's Usage
                                                            section and in every `--help`
    cli_test.py --argonaut BIN --source-dir DIR e2e        say/listen/locate/bus/phonemes: round
                                                            trips, bad files -> 1, bad options -> 2
    cli_test.py --argonaut BIN --source-dir DIR fuzz [--seed N] [--runs N] [--rss-limit-mb M]
                                                            random options in and out of range

Exit codes are the contract every command shares (tools/argonaut/command.hpp): 0 ok, 1 input or
runtime error, 2 usage error. Anything else (a signal, a sanitizer's report, a hang) fails.
Only the Python standard library is used; every run happens in a fresh temporary directory.
"""
import argparse
import json
import math
import os
import pty
import random
import re
import shlex
import signal
import struct
import subprocess
import sys
import tempfile
import time
import wave

# Sanitizer builds: a report must not look like exit 1, and a refused huge allocation must be a
# std::bad_alloc (as without ASan), not an abort.
SAN_ENV = {
    "ASAN_OPTIONS": "exitcode=99:allocator_may_return_null=1:detect_leaks=1",
    "UBSAN_OPTIONS": "halt_on_error=1:exitcode=99:print_stacktrace=1",
    "LSAN_OPTIONS": "exitcode=99",
}
FAILURES = []
GNU_TIME = "/usr/bin/time"  # Debian package "time" (tools/install-deps.sh)
TIME_SCALE = float(os.environ.get("ARGONAUT_TEST_TIME_SCALE", "1"))  # >1 under sanitizers


def fail(what):
    FAILURES.append(what)
    print("FAIL: " + what, flush=True)


class Result:
    def __init__(self, code, out, err, maxrss_kb, wall_s, timed_out):
        self.code, self.out, self.err = code, out, err
        self.maxrss_mb = maxrss_kb / 1024.0
        self.wall_s, self.timed_out = wall_s, timed_out


def opens_audio_devices(argv):
    """A command that initialises PortAudio: devices, say --play or --ack, listen/locate --live."""
    words = argv.split() if isinstance(argv, str) else [str(a) for a in argv]
    return "devices" in words or "--play" in words or "--live" in words or "--ack" in words


def run(argv, cwd, timeout_s=120, stdin=None, shell=False):
    """Runs argv (a list, or a shell string when shell=True). A run that outlasts timeout_s is
    killed and reported as timed out. The peak RSS of a list argv is measured by GNU time (its
    wait4() rusage of argonaut): wait4() here would count this Python process too, since a
    forked child's peak includes the parent's pages until exec."""
    rss_file = None
    if not shell:
        rss_file = tempfile.NamedTemporaryFile(prefix="argonaut-rss-", delete=False)
        rss_file.close()
        argv = [GNU_TIME, "-o", rss_file.name, "-f", "%M"] + list(argv)
    env = dict(os.environ)
    env.update(SAN_ENV)
    if opens_audio_devices(argv):
        # PortAudio's host APIs (ALSA and JACK plugins, dlopen'ed and closed at Pa_Terminate)
        # leak a few calloc'ed blocks in modules already unloaded when LeakSanitizer reports, so
        # it cannot even name them: not argonaut's memory. ASan's other checks stay on.
        env["ASAN_OPTIONS"] = SAN_ENV["ASAN_OPTIONS"].replace("detect_leaks=1", "detect_leaks=0")
    env["PATH"] = os.path.dirname(ARGONAUT) + os.pathsep + env.get("PATH", "")
    out_f = tempfile.TemporaryFile()
    err_f = tempfile.TemporaryFile()
    in_f = None
    if stdin is not None:
        in_f = tempfile.TemporaryFile()
        in_f.write(stdin)
        in_f.seek(0)
    t0 = time.monotonic()
    p = subprocess.Popen(argv, cwd=cwd, env=env, stdout=out_f, stderr=err_f,
                         stdin=in_f if in_f else subprocess.DEVNULL, shell=shell,
                         executable="/bin/bash" if shell else None, start_new_session=True)
    timed_out = False
    deadline = t0 + timeout_s * TIME_SCALE
    while True:
        pid, status, usage = os.wait4(p.pid, os.WNOHANG)
        if pid != 0:
            break
        if time.monotonic() > deadline:
            timed_out = True
            os.killpg(p.pid, signal.SIGKILL)
            pid, status, usage = os.wait4(p.pid, 0)
            break
        time.sleep(0.01)
    p.returncode = 0  # reaped by wait4; keep Popen from waiting again
    wall = time.monotonic() - t0
    code = os.waitstatus_to_exitcode(status)
    maxrss_kb = usage.ru_maxrss
    if rss_file is not None:
        lines = open(rss_file.name).read().split("\n")
        os.unlink(rss_file.name)
        signalled = [ln for ln in lines if "terminated by signal" in ln]
        if signalled:  # GNU time exits 128 + N; say which signal
            code = -int(signalled[0].split()[-1])
        nums = [ln for ln in lines if ln.strip().isdigit()]
        maxrss_kb = int(nums[-1]) if nums else 0
    out_f.seek(0)
    err_f.seek(0)
    return Result(code, out_f.read().decode("utf-8", "replace"),
                  err_f.read().decode("utf-8", "replace"), maxrss_kb, wall, timed_out)


def show(cmd):
    return cmd if isinstance(cmd, str) else " ".join(shlex.quote(a) for a in cmd)


def expect(cmd, r, code, what=""):
    """Checks the exit code; on failure prints the command line and its output."""
    if r.timed_out:
        fail(f"{show(cmd)}: timed out after {r.wall_s:.0f} s {what}")
        return False
    if r.code != code:
        fail(f"{show(cmd)}: exit {r.code}, expected {code} {what}\n  stdout: {r.out[-800:]}\n"
             f"  stderr: {r.err[-800:]}")
        return False
    return True


def argo(cwd, *args, code=None, timeout_s=120, stdin=None, what=""):
    cmd = [ARGONAUT] + [str(a) for a in args]
    r = run(cmd, cwd, timeout_s=timeout_s, stdin=stdin)
    if code is not None:
        expect(cmd, r, code, what)
    return r


# ---------------------------------------------------------------------------------- fixtures
SQUARE_SIDE_M = 0.15
SQUARE_MICS = [[0.075, 0.075, 0.0], [-0.075, 0.075, 0.0], [-0.075, -0.075, 0.0],
               [0.075, -0.075, 0.0]]


def read_wav_mono16(path):
    with wave.open(path, "rb") as w:
        assert w.getsampwidth() == 2 and w.getnchannels() == 1, path
        data = w.readframes(w.getnframes())
        return list(struct.unpack("<%dh" % (len(data) // 2), data)), w.getframerate()


def write_wav16(path, channels, rate):
    n = len(channels[0])
    with wave.open(path, "wb") as w:
        w.setnchannels(len(channels))
        w.setsampwidth(2)
        w.setframerate(rate)
        frames = bytearray()
        for i in range(n):
            for ch in channels:
                frames += struct.pack("<h", max(-32768, min(32767, int(round(ch[i])))))
        w.writeframes(bytes(frames))


def far_field(mono, rate, azimuth_deg, seed=7, noise=30.0):
    """The 4 channels of the square array for a far-field source at azimuth_deg (counter-
    clockwise from x forward), with delays rounded to whole samples and independent noise."""
    rng = random.Random(seed)
    az = math.radians(azimuth_deg)
    ux, uy = math.cos(az), math.sin(az)
    c = 343.2
    delays = [-(m[0] * ux + m[1] * uy) / c for m in SQUARE_MICS]
    d0 = min(delays)
    shifts = [int(round((d - d0) * rate)) for d in delays]
    pad = max(shifts) + 1
    chans = []
    for s in shifts:
        x = [0.0] * s + [float(v) for v in mono] + [0.0] * (pad - s)
        chans.append([v + rng.gauss(0.0, noise) for v in x])
    return chans


def make_fixtures(d):
    """The input files the examples name: hello.wav, recording.wav, a 4-channel room.wav heard
    by square.json with the talker at 60 degrees, node.json on a pty (kept open by the caller)."""
    argo(d, "say", "--out", "hello.wav", "hello robot", code=0)
    argo(d, "say", "--out", "recording.wav", "--from", "4", "recording", code=0)
    argo(d, "say", "--out", "call.wav", "come here robot, come here", code=0)
    mono, rate = read_wav_mono16(os.path.join(d, "call.wav"))
    write_wav16(os.path.join(d, "room.wav"), far_field(mono, rate, 60.0), rate)
    with open(os.path.join(d, "square.json"), "w") as f:
        json.dump({"mics": SQUARE_MICS, "mount": {"x_m": 0, "y_m": 0, "yaw_deg": 0}}, f)
    master, slave = pty.openpty()
    node = {"role": "node", "address": "2", "telemetry_port": 0,
            "links": [{"path": os.ttyname(slave), "baud": 115200}]}
    with open(os.path.join(d, "node.json"), "w") as f:
        json.dump(node, f)
    # robot.json: the shipped one-process example, its simulated caller heard as fast as it
    # decodes (one call), so that a run takes a fraction of a second
    robot = json.loads(argo(d, "robot", "--print-example", "sim", code=0).out)
    robot["audio"]["realtime"] = False
    robot["audio"]["simulated"]["calls"] = 1
    with open(os.path.join(d, "robot.json"), "w") as f:
        json.dump(robot, f)
    # fleet.json: the Foxglove bridge on an ephemeral loopback port (no broker or DDS peer
    # needed), and a recorded log for it to replay (overwritten by `robot ... > run.jsonl`)
    with open(os.path.join(d, "fleet.json"), "w") as f:
        json.dump({"robot": {"name": "B"}, "fleet": {"foxglove": {"port": 0}}}, f)
    with open(os.path.join(d, "run.jsonl"), "w") as f:
        for k in range(5):
            f.write(json.dumps({"event": "odom", "t_s": 0.1 * k, "node": "motion", "x_m": 0.1 * k,
                                "y_m": 0, "yaw_rad": 0, "v_m_s": 1, "omega_rad_s": 0}) + "\n")
        f.write(json.dumps({"event": "bearing", "t_s": 0.5, "node": "hearing",
                            "azimuth_deg": 42.0, "confidence": 0.9, "track": 1}) + "\n")
    return (master, slave)


# ---------------------------------------------------------------------------------- examples
def strip_note(line):
    """An example line without its trailing note: '# comment' or '   (letter mode)'."""
    line = re.sub(r"\s{2,}#.*$", "", line)
    line = re.sub(r"\s{2,}\([^)]*\)\s*$", "", line)
    return line.strip()


def readme_examples(source_dir):
    """The `argonaut ...` lines of README.md's Usage section, with what a '# prints: X' note
    says the command prints."""
    text = open(os.path.join(source_dir, "README.md"), encoding="utf-8").read()
    m = re.search(r"^## Usage\n(.*?)(?=^## )", text, re.S | re.M)
    assert m, "README.md has no '## Usage' section"
    out = []
    for line in m.group(1).splitlines():
        if not line.startswith("    argonaut "):
            continue
        prints = re.search(r"#\s*prints:\s*(.*)$", line)
        out.append((strip_note(line), prints.group(1).strip() if prints else None, "README.md"))
    return out


def subcommands(d):
    r = argo(d, "--help", code=0)
    m = re.search(r"^Subcommands:\n(.*?)(?:\n\n|\Z)", r.out, re.S | re.M)
    assert m, "argonaut --help lists no subcommands:\n" + r.out
    # a name is indented by two spaces; its description's further lines by more
    names = [mm.group(1) for mm in re.finditer(r"^  ([a-z][a-z0-9-]*)(?:\s|$)", m.group(1), re.M)]
    assert len(names) >= 8, f"argonaut --help lists {names}"
    return names


def help_examples(d):
    """Every line of `argonaut --help` and `argonaut <cmd> --help` that is an argonaut command
    line (indented, or after 'Example:'), so that a new example is tested without a change here."""
    out = []
    for cmd in [None] + subcommands(d):
        r = argo(d, *([cmd, "--help"] if cmd else ["--help"]), code=0)
        for line in r.out.splitlines():
            s = re.sub(r"^\s*Examples?(\s*\([^)]*\))?:\s*", "", line).strip()
            if s.startswith("argonaut ") and (line.startswith(" ") or "Example" in line):
                out.append((strip_note(s), None, f"argonaut {cmd or ''} --help".replace("  ", " ")))
    return out, subcommands(d)


def shell_form(example):
    """The example as it runs here: a player is replaced by a file; `argonaut bus` without a
    --duration gets a bounded one."""
    cmd = re.sub(r"\|\s*aplay\s*$", "> played.wav", example)
    if (re.match(r"argonaut bus\b(?! (send|nodes)\b)", cmd) and "--duration" not in cmd and
            "--help" not in cmd):
        cmd += " --duration 2"
    return cmd


def test_examples(source_dir, only_fast):
    with tempfile.TemporaryDirectory(prefix="argonaut-examples-") as d:
        fds = make_fixtures(d)
        found, cmds = help_examples(d)
        examples = readme_examples(source_dir) + found
        expanded = []
        for cmd, prints, where in examples:
            if "<command>" in cmd:  # `argonaut <command> --help`: each of them
                expanded += [(cmd.replace("<command>", c), None, where) for c in cmds]
            else:
                expanded.append((cmd, prints, where))
        if len(expanded) < 20:
            fail(f"only {len(expanded)} examples found in README.md and --help; extraction broke?")
        seen = set()
        for cmd, prints, where in expanded:
            sh = shell_form(cmd)
            if sh in seen:
                continue
            seen.add(sh)
            slow = (re.match(r"argonaut (demo|seek)\b", sh) and "--fast" not in sh and
                    "--help" not in sh)
            if only_fast and slow:
                print(f"examples: {sh}  [left to the release build: a full simulation]")
                continue
            r = run(sh, d, timeout_s=600, shell=True)
            ok = expect(sh, r, 0, f"(example from {where})")
            if ok and prints is not None and prints not in r.out:
                fail(f"{sh}: README says it prints '{prints}', got '{r.out.strip()}'")
            if ok and "played.wav" in sh:  # what the player would have played
                said = shlex.split(sh.split("|")[0].split(">")[0])[-1]
                heard = argo(d, "listen", "--profile", "default,robust", "played.wav", code=0)
                if heard.out != said + "\n":
                    fail(f"{sh}: the played audio decodes to {heard.out!r}, not {said!r}")
            print(f"examples: {sh}  -> exit {r.code} in {r.wall_s:.1f} s", flush=True)
        for fd in fds:
            os.close(fd)


# ---------------------------------------------------------------------------------- e2e
def test_say_listen(d):
    r = argo(d, "say", "--out", "a.wav", "hello robot", code=0)
    r = argo(d, "listen", "a.wav", code=0)
    if r.out != "hello robot\n":
        fail(f"listen a.wav printed {r.out!r}, expected 'hello robot'")
    r = argo(d, "listen", "--json", "a.wav", code=0)
    try:
        j = json.loads(r.out.splitlines()[0])
        if not (j["ok"] and j["text"] == "hello robot" and j["from"] == 0 and j["to"] == 255):
            fail(f"listen --json: {j}")
    except (ValueError, IndexError, KeyError) as e:
        fail(f"listen --json output is not one JSON object per line ({e}): {r.out!r}")
    # addresses, a profile and a rate; the decoder hears the profile it is told
    argo(d, "say", "--profile", "robust", "--from", "3", "--to", "7", "--rate", "16000", "--out",
         "r.wav", "come here", code=0)
    r = argo(d, "listen", "--json", "--profile", "robust", "r.wav", code=0)
    j = json.loads(r.out.splitlines()[0]) if r.out else {}
    if not (j.get("text") == "come here" and j.get("from") == 3 and j.get("to") == 7):
        fail(f"robust round trip: {r.out!r}")
    # letter mode
    argo(d, "say", "--alphabet", "latin", "--out", "l.wav", "HELLO", code=0)
    r = argo(d, "listen", "--alphabet", "latin", "l.wav", code=0)
    if r.out.strip() != "HELLO":
        fail(f"latin round trip printed {r.out!r}")
    # a text of several frames comes back as one line
    long_text = "The quick brown fox jumps over the lazy dog. " * 2
    argo(d, "say", "--out", "long.wav", long_text, code=0)
    r = argo(d, "listen", "long.wav", code=0)
    if r.out != long_text + "\n":
        fail(f"multi-frame round trip printed {r.out!r}")
    # standard output to standard input
    s = argo(d, "say", "--out", "-", "pipe", code=0)
    r = run([ARGONAUT, "listen", "-"], d, stdin=open(os.path.join(d, "a.wav"), "rb").read())
    expect("listen - < a.wav", r, 0)
    if r.out != "hello robot\n":
        fail(f"listen - printed {r.out!r}")
    r = run(f"{shlex.quote(ARGONAUT)} say --out - pipe | {shlex.quote(ARGONAUT)} listen -", d,
            shell=True)
    if expect("say --out - pipe | listen -", r, 0) and r.out != "pipe\n":
        fail(f"say | listen printed {r.out!r}")
    del s
    # silence: read fine, no message -> 0 and nothing on stdout
    write_wav16(os.path.join(d, "silence.wav"), [[0.0] * 48000], 48000)
    r = argo(d, "listen", "silence.wav", code=0)
    if r.out:
        fail(f"listen silence.wav printed {r.out!r}")


def test_listen_exit_codes(d):
    with open(os.path.join(d, "text.wav"), "w") as f:
        f.write("this is not audio\n")
    open(os.path.join(d, "empty.wav"), "w").close()
    for bad in ["text.wav", "empty.wav", "missing.wav"]:
        r = argo(d, "listen", bad, code=1, what="(unreadable input)")
        if "argonaut listen" not in r.err:
            fail(f"listen {bad}: no reason on stderr: {r.err!r}")
    # one bad input among good ones: the good ones are decoded, the exit status says 1
    r = argo(d, "listen", "a.wav", "missing.wav", code=1)
    if "hello robot" not in r.out:
        fail(f"listen a.wav missing.wav lost the good file: {r.out!r}")
    # the default profile at a rate its band does not fit: an input error, with the rate
    argo(d, "say", "--profile", "robust", "--rate", "8000", "--out", "r8.wav", "x", code=0)
    r = argo(d, "listen", "r8.wav", code=1, what="(default profile at 8 kHz)")
    m = re.search(r"at least (\d+) Hz", r.err)
    if not m:
        fail(f"listen r8.wav: no minimum rate in the message: {r.err!r}")
    else:
        check_min_rate_documented(int(m.group(1)))
    usage = [["--alphabet", "klingon", "a.wav"], ["--profile", "nosuch", "a.wav"],
             ["--profile", "default@9", "a.wav"], ["--profile", "robust:latin", "a.wav"],
             [], ["--bogus", "a.wav"], ["--array-window", "nan", "a.wav"],
             ["--array-window", "1e9", "a.wav"], ["--temperature", "inf", "a.wav"],
             ["--estimator", "bogus", "a.wav"],
             ["--alphabet", "/nonexistent/set.txt", "a.wav"]]
    for args in usage:
        argo(d, "listen", *args, code=2, what="(usage error)")
    # a usage error wins over the inputs: nothing is decoded
    r = argo(d, "listen", "--alphabet", "klingon", "missing.wav", code=2)


SOURCE_DIR = None


def check_min_rate_documented(rate_hz):
    """The minimum input rate of the default profile that listen enforces is the one README.md,
    docs/PHONEMES.md and `argonaut listen --help` give."""
    khz = f"{rate_hz / 1000:.1f}".rstrip("0").rstrip(".")
    for doc in ["README.md", "docs/PHONEMES.md"]:
        text = open(os.path.join(SOURCE_DIR, doc), encoding="utf-8").read()
        if str(rate_hz) not in text.replace(",", "") and f"{khz} kHz" not in text:
            fail(f"{doc} does not give the default profile's minimum input rate, {rate_hz} Hz "
                 f"({khz} kHz), that listen enforces")


def test_say_options(d):
    bad = [["--gap", "1e9"], ["--gap", "nan"], ["--gap", "-1"], ["--gap", "inf"],
           ["--rate", "nan"], ["--rate", "1e12"], ["--rate", "-48000"], ["--rate", "100"],
           ["--from", "256"], ["--from", "-1"], ["--to", "x"], ["--format", "mp3"],
           ["--alphabet", "klingon"], ["--profile", "nosuch"], ["--profile", "robust", "-a",
                                                                  "latin"]]
    for args in bad:
        argo(d, "say", "--out", "x.wav", *args, "hello", code=2, what="(bad option)")
    argo(d, "say", "hello", code=2, what="(no --out)")
    argo(d, "say", "--out", "x.wav", code=2, what="(no text)")
    argo(d, "say", "--out", "/nonexistent/dir/x.wav", "hello", code=1, what="(unwritable)")
    # the largest gap is accepted and bounded: 2 frames, at most 10 s of silence between
    argo(d, "say", "--gap", "10", "--profile", "robust", "--rate", "8000", "--out", "g.wav",
         "The quick brown fox jumps over the lazy dog.", code=0)


def test_locate(d):
    r = argo(d, "locate", "room.wav", "--array", "square.json", "--json", code=0)
    last = json.loads(r.out.splitlines()[-1]) if r.out else {}
    az = last.get("final_azimuths_deg", [])
    if not az or abs((az[0] - 60.0 + 180) % 360 - 180) > 10:
        fail(f"locate room.wav: final azimuths {az}, the talker is at 60 deg (tolerance 10)")
    r = argo(d, "locate", "room.wav", "--array", "square.json", code=0)
    try:
        plain = float(r.out.strip().splitlines()[-1].split()[0])
        if abs((plain - 60.0 + 180) % 360 - 180) > 10:
            fail(f"locate plain: last line {r.out.splitlines()[-1]!r}")
    except (ValueError, IndexError):
        fail(f"locate plain output: {r.out[-300:]!r}")
    with open(os.path.join(d, "bad.json"), "w") as f:
        f.write("{\"mics\": ")
    with open(os.path.join(d, "two.json"), "w") as f:
        json.dump({"mics": [[0, 0.1, 0], [0, -0.1, 0]]}, f)
    inputs = [["missing.wav", "--array", "square.json"], ["room.wav", "--array", "missing.json"],
              ["room.wav", "--array", "bad.json"], ["room.wav", "--array", "two.json"],
              ["text.wav", "--array", "square.json"], ["a.wav", "--array", "square.json"]]
    for args in inputs:
        argo(d, "locate", *args, code=1, what="(bad input)")
    usage = [["--sources", "0"], ["--sources", "9"], ["--sources", "-1"], ["--sources", "nan"],
             ["--estimator", "bogus"], ["--temperature", "nan"], ["--temperature", "1e9"],
             ["--frame", "world"], ["--bogus"]]
    for args in usage:
        argo(d, "locate", "room.wav", "--array", "square.json", *args, code=2, what="(usage)")
    argo(d, "locate", "room.wav", code=2, what="(no --array)")
    # --odometry: the robot's yaw (t_s,yaw_deg); --frame world turns bearings by it. A still
    # yaw of 30 deg puts the talker (60 deg in the array) at 90 deg in the world.
    odo = {"still.csv": "t_s,yaw_deg\n0,30\n100,30\n",
           "bad_cols.csv": "t_s,yaw_deg\n0,1,2\n", "bad_num.csv": "t_s,yaw_deg\n0,x\n",
           "bad_order.csv": "0,0\n2,1\n1,2\n", "bad_nan.csv": "0,nan\n",
           "empty.csv": "t_s,yaw_deg\n", "neg.csv": "-1,0\n"}
    for name, text in odo.items():
        with open(os.path.join(d, name), "w") as f:
            f.write(text)
    r = argo(d, "locate", "room.wav", "--array", "square.json", "--json", "--frame", "world",
             "--odometry", "still.csv", code=0)
    last = json.loads(r.out.splitlines()[-1]) if r.out else {}
    az = last.get("final_azimuths_deg", [])
    if not az or abs((az[0] - 90.0 + 180) % 360 - 180) > 10 or last.get("frame") != "world":
        fail(f"locate --frame world --odometry still.csv: {last}, expected 90 deg (60 + 30)")
    for name in ["bad_cols.csv", "bad_num.csv", "bad_order.csv", "bad_nan.csv", "empty.csv",
                 "neg.csv", "missing.csv"]:
        r = argo(d, "locate", "room.wav", "--array", "square.json", "--odometry", name, code=1,
                 what="(bad odometry)")
        if name not in r.err:
            fail(f"locate --odometry {name}: the error does not name the file: {r.err!r}")
    # No bearing at all (digital silence): the last line is nan, and stderr says why.
    write_wav16(os.path.join(d, "silent4.wav"), [[0.0] * 16000 for _ in range(4)], 16000)
    r = argo(d, "locate", "silent4.wav", "--array", "square.json", code=0)
    lines = r.out.strip().splitlines()
    if not lines or lines[-1].strip() != "nan" or "no source" not in r.err:
        fail(f"locate silent4.wav: last line {lines[-1:]!r}, stderr {r.err!r}: expected nan and why")
    for n in ["1", "8"]:
        argo(d, "locate", "room.wav", "--array", "square.json", "--sources", n, code=0)


def test_bus(d):
    cmd = [ARGONAUT, "bus", "-c", "node.json", "--monitor", "--duration", "1"]
    r = run(cmd, d, timeout_s=30)
    if expect(cmd, r, 0) and "telemetry on 127.0.0.1:" not in r.out:
        fail(f"bus node: no telemetry line: {r.out!r}")
    if r.wall_s > 10 * TIME_SCALE:
        fail(f"bus --duration 1 ran {r.wall_s:.1f} s")
    for v in ["-1", "nan", "inf", "-inf", "1e300", "x"]:
        argo(d, "bus", "-c", "node.json", "--duration", v, code=2, timeout_s=10,
             what="(bad --duration)")
    # An unreadable config is an input error (1); a config that is not valid is a usage error (2)
    # whose message names the key's path (issue 11).
    argo(d, "bus", "-c", "missing.json", "--duration", "0.5", code=1, timeout_s=20,
         what="(missing config)")
    dev = "/dev/null"  # exists; every config below is refused before a port is opened
    with open(os.path.join(d, "bad.json"), "w") as f:
        f.write("{\"role\": ")
    bad = {
        "bad.json": (None, "not JSON"),
        "badrole.json": ({"role": "king"}, "role:"),
        "noaddr.json": ({"role": "node", "address": "999"}, "address:"),
        "missingaddr.json": ({"role": "node", "telemetry_port": 0}, "address: is required"),
        "port70000.json": ({"role": "node", "address": "2", "telemetry_port": 70000},
                           "telemetry_port: must be an integer in 0..65535"),
        "port99999.json": ({"role": "node", "address": "2", "telemetry_port": 99999},
                           "telemetry_port:"),
        "portneg.json": ({"role": "node", "address": "2", "telemetry_port": -1},
                         "telemetry_port:"),
        "portstr.json": ({"role": "node", "address": "2", "telemetry_port": "5555"},
                         "telemetry_port: must be an integer"),
        "child300.json": ({"role": "hub", "address": "1",
                           "links": [{"path": dev, "child": 300}]},
                          "links[0].child: must be an integer in 1..254"),
        "nopath.json": ({"role": "node", "address": "2",
                         "links": [{"path": "/nonexistent/ttyUSB9"}]}, "links[0].path:"),
        "baudneg.json": ({"role": "node", "address": "2", "links": [{"path": dev, "baud": -5}]},
                         "links[0].baud:"),
        "baud12345.json": ({"role": "node", "address": "2",
                            "links": [{"path": dev, "baud": 12345}]}, "links[0].baud:"),
        "unknown.json": ({"role": "node", "address": "2", "telemtry_port": 5555},
                         "telemtry_port: unknown key"),
        "unknownlink.json": ({"role": "node", "address": "2",
                              "links": [{"path": dev, "speed": 9600}]},
                             "links[0].speed: unknown key"),
        "linksobj.json": ({"role": "node", "address": "2", "links": {"path": dev}},
                          "links: must be a list"),
        "faults.json": ({"role": "bridge", "a": dev, "b": dev, "faults": {"drop": 2}},
                        "faults.drop: must be a number in [0, 1]"),
        "hubboth.json": ({"role": "hub", "address": "1",
                          "links": [{"path": dev, "child": 2, "uplink": True}]},
                         "links[0]:"),
    }
    for name, (cfg, msg) in bad.items():
        if cfg is not None:
            with open(os.path.join(d, name), "w") as f:
                json.dump(cfg, f)
        r = argo(d, "bus", "-c", name, "--duration", "0.5", code=2, timeout_s=20,
                 what="(bad config)")
        if r.code == 2 and msg not in r.err:
            fail(f"bus -c {name}: the message does not say {msg!r}: {r.err!r}")
    argo(d, "bus", "--duration", "1", code=2, what="(no --config)")


def test_phonemes(d):
    r = argo(d, "phonemes", "--profile", "default", code=0)
    if not r.out.startswith("profile default: coded mode"):
        fail(f"phonemes --profile default: {r.out[:200]!r}")
    r = argo(d, "phonemes", "--alphabet", "latin", code=0)
    if "letter mode" not in r.out or len(r.out.splitlines()) < 27:
        fail(f"phonemes --alphabet latin lists {len(r.out.splitlines())} lines")
    argo(d, "phonemes", "--alphabet", "latin", "--svg", "l.svg", code=0)
    if not os.path.getsize(os.path.join(d, "l.svg")):
        fail("phonemes --svg wrote an empty file")
    argo(d, "phonemes", "--svg", "/nonexistent/dir/x.svg", code=1, what="(unwritable)")
    for args in [["--profile", "nosuch"], ["--alphabet", "klingon"],
                 ["--profile", "default", "--alphabet", "latin"], ["extra"]]:
        argo(d, "phonemes", *args, code=2, what="(usage)")


def test_demo_seek_options(d):
    """Option checks of demo (and a quick --fast run): refused before anything is simulated."""
    for args in [["--max-time", "nan"], ["--max-time", "1e9"], ["--snr", "inf"],
                 ["--caller", "100"], ["--start-y", "-1"], ["--rt60", "nan"], ["--stop", "0"],
                 ["--period", "inf"], ["--stop", "nan"], ["--seed", "x"], ["--seed", "-1"],
                 ["--profile", "nosuch"]]:
        argo(d, "demo", "--quiet", "--out-dir", "demo-bad", *args, code=2,
             timeout_s=60, what="(usage)")
    # the demo's option --fast (a bearing model) went with issue 14: the link needs the audio
    argo(d, "demo", "--fast", "--quiet", "--out-dir", "demo-bad", code=2, timeout_s=60,
         what="(usage)")
    # a short run whose conversation cannot finish: exit 1 with the failed stage on stderr
    r = argo(d, "demo", "--quiet", "--max-time", "2", "--out-dir", "demo-short", timeout_s=120)
    expect("demo --quiet --max-time 2", r, 1)
    if "stage 1 of 5 FAILED" not in r.err:
        fail(f"demo --max-time 2: no failed stage on stderr: {r.err!r}")
    top = argo(d, code=2, what="(no subcommand)")
    del top
    argo(d, "nosuch", code=2)
    argo(d, "--version", code=0)


def test_e2e():
    with tempfile.TemporaryDirectory(prefix="argonaut-e2e-") as d:
        fds = make_fixtures(d)
        for t in [test_say_listen, test_listen_exit_codes, test_say_options, test_locate,
                  test_bus, test_phonemes, test_demo_seek_options]:
            print(f"e2e: {t.__name__}", flush=True)
            t(d)
        for fd in fds:
            os.close(fd)


# ---------------------------------------------------------------------------------- fuzz
HOSTILE = ["nan", "NaN", "inf", "-inf", "-1", "0", "-0", "1e9", "1e308", "-1e308", "1e-320",
           "18446744073709551616", "4294967296", "abc", "", "0x10", "1,2", "3,", ",", "1;2",
           "1e9,0,0", "nan,0,0", "0,0,inf", "1e6,1e6", "-1e9,2,0.5"]


def number(rng, lo, hi):
    return f"{rng.uniform(lo, hi):.6g}"


def pose(rng, lo=-3, hi=3):
    """A pose x,y,theta: near the start, or (one time in five) far away, up to 1e10 m."""
    scale = 10 ** rng.uniform(0, 10) if rng.random() < 0.2 else 1.0
    return (f"{number(rng, lo * scale, hi * scale)},{number(rng, lo * scale, hi * scale)},"
            f"{number(rng, -3.2, 3.2)}")


def value(rng, good):
    """A value from the option's valid domain half of the time, else a hostile one (or a
    valid-looking number far out of range)."""
    r = rng.random()
    if r < 0.7:
        return good(rng)
    if r < 0.9:
        return rng.choice(HOSTILE)
    return f"{rng.choice([-1, 1]) * 10 ** rng.uniform(-3, 12):.6g}"


# command -> (fixed arguments, {option: generator of a good value}, flags)
def specs():
    say = {"--profile": lambda r: r.choice(["default", "robust", "letters", "default@1",
                                            "robust@3", "letters:hex"]),
           "--from": lambda r: str(r.randint(0, 255)), "--to": lambda r: str(r.randint(0, 255)),
           "--rate": lambda r: r.choice(["8000", "16000", "44100", "48000", number(r, 8000,
                                                                                   96000)]),
           "--format": lambda r: r.choice(["pcm8", "pcm16", "pcm24", "pcm32", "float"]),
           "--gap": lambda r: number(r, 0, 2)}
    listen = {"--profile": say["--profile"],
              "--alphabet": lambda r: r.choice(["latin", "hex", "binary", "russian"]),
              "--array": lambda r: "square.json", "--estimator": lambda r: r.choice(
                  ["SRP-PHAT", "GCC-PHAT", "MUSIC", "NormMUSIC"]),
              "--bearing-frame": lambda r: r.choice(["array", "robot"]),
              "--array-window": lambda r: number(r, 1, 60),
              "--temperature": lambda r: number(r, -20, 40)}
    locate = {"--array": lambda r: "square.json",
              "--frame": lambda r: r.choice(["array", "robot"]),
              "--odometry": lambda r: r.choice(["still.csv", "missing.csv"]),
              "--estimator": listen["--estimator"],
              "--sources": lambda r: str(r.randint(1, 8)),
              "--temperature": listen["--temperature"], "--svg": lambda r: "t.svg"}
    phon = {"--profile": say["--profile"], "--alphabet": listen["--alphabet"],
            "--svg": lambda r: "p.svg"}
    plan = {"--start": lambda r: pose(r), "--goal": lambda r: pose(r),
            "--clearance": lambda r: number(r, 0, 0.3), "--radius": lambda r: number(r, 0.02, 0.1),
            "--half-track": lambda r: number(r, 0.05, 0.3), "--wmax": lambda r: number(r, 5, 30),
            "--cruise": lambda r: number(r, 0.1, 0.6), "--train": lambda r: str(r.randint(0, 4)),
            "--hinge-c": lambda r: number(r, 0.1, 0.3), "--hinge-d": lambda r: number(r, 0.1, 0.3),
            "--obstacle": lambda r: "1,-0.5;2,-0.5;2,0.5;1,0.5",
            "--csv": lambda r: "p.csv", "--svg": lambda r: "p.svg"}
    seek = {"--source": lambda r: f"{number(r, 0.5, 7.5)},{number(r, 0.5, 5.5)}",
            "--start": lambda r: f"{number(r, 0.5, 7.5)},{number(r, 0.5, 5.5)},"
                                 f"{number(r, -3, 3)}",
            "--noise-deg": lambda r: number(r, 0, 10), "--rt60": lambda r: number(r, 0, 1),
            "--snr": lambda r: number(r, 0, 40), "--seed": lambda r: str(r.randint(0, 99)),
            "--stop": lambda r: number(r, 0.3, 1), "--period": lambda r: number(r, 1, 5),
            "--max-time": lambda r: number(r, 5, 40),
            "--csv": lambda r: "s.csv", "--svg": lambda r: "s.svg"}
    demo = {"--seed": seek["--seed"], "--rt60": seek["--rt60"], "--snr": seek["--snr"],
            "--stop": lambda r: number(r, 0.2, 1), "--period": lambda r: number(r, 1, 5),
            "--caller": lambda r: number(r, 0.5, 7.5), "--caller-y": lambda r: number(r, 0.5, 5.5),
            "--start-x": lambda r: number(r, 0.5, 7.5), "--start-y": lambda r: number(r, 0.5, 5.5),
            "--profile": lambda r: "default"}
    bus = {"--duration": lambda r: number(r, 0.05, 0.5)}
    robot = {"--seconds": lambda r: number(r, 0.1, 3)}
    return {
        "say": (["--out", "f.wav", "The quick brown fox jumps over the lazy dog, says the fuzzer."],
                say, []),
        "listen": (["call.wav"], listen, ["--json"]),
        "locate": (["room.wav", "--array", "square.json"], locate, ["--json"]),
        "phonemes": ([], phon, []),
        "plan": (["--goal", "1,0.5,0.5", "--csv", "p.csv", "--svg", "p.svg"], plan, []),
        "seek": (["--fast", "--quiet", "--csv", "s.csv", "--svg", "s.svg"], seek, []),
        # (short: a whole conversation takes ~15 s; these runs end at the 1 s time limit, exit 1)
        "demo": (["--quiet", "--out-dir", "demo-out", "--max-time", "1"], demo, ["--verbose"]),
        "bus": (["-c", "node.json"], bus, ["--monitor"]),
        "robot": (["-c", "robot.json", "--no-stdin"], robot, ["--json", "--check"]),
    }


def test_fuzz(seed, runs, rss_limit_mb, budget_s):
    print(f"fuzz: seed {seed}, {runs} runs, peak RSS limit {rss_limit_mb or 'none'} MB "
          f"(rerun: cli_test.py ... fuzz --seed {seed} --runs {runs})", flush=True)
    rng = random.Random(seed)
    table = specs()
    names = sorted(table)
    t_start = time.monotonic()
    worst = {}
    codes = {}
    with tempfile.TemporaryDirectory(prefix="argonaut-fuzz-") as d:
        fds = make_fixtures(d)
        for i in range(runs):
            if time.monotonic() - t_start > budget_s:
                print(f"fuzz: time budget {budget_s} s reached after {i} runs", flush=True)
                break
            name = names[i % len(names)]
            fixed, opts, flags = table[name]
            args = list(fixed)
            chosen = rng.sample(sorted(opts), k=min(len(opts), rng.randint(1, 3)))
            if name == "bus":
                chosen = ["--duration"]
            for opt in chosen:
                if name == "bus" and opt == "--duration":
                    # 0 (run until SIGINT) and long valid runs are out of a bounded test
                    v = rng.choice(["nan", "inf", "-1", "-inf", "1e9", "abc", "0.2", "0.05",
                                    "0.5", "1e-9"])
                else:
                    v = value(rng, opts[opt])
                args += [opt, v]
            for fl in flags:
                if rng.random() < 0.5:
                    args.append(fl)
            cmd = [ARGONAUT, name] + args
            r = run(cmd, d, timeout_s=60)
            line = f"seed {seed} run {i}: {show(cmd)}"
            codes[(name, r.code)] = codes.get((name, r.code), 0) + 1
            worst[name] = max(worst.get(name, 0), r.maxrss_mb)
            if r.timed_out:
                fail(f"{line}: hung (killed after {r.wall_s:.0f} s)")
            elif r.code not in (0, 1, 2):
                fail(f"{line}: exit {r.code} (a signal or a sanitizer's report)\n"
                     f"  stderr: {r.err[-1500:]}")
            elif r.code != 0 and not (r.err.strip() or r.out.strip()):
                fail(f"{line}: exit {r.code} without a word why")
            if rss_limit_mb and r.maxrss_mb > rss_limit_mb:
                fail(f"{line}: peak RSS {r.maxrss_mb:.0f} MB > {rss_limit_mb} MB")
        for fd in fds:
            os.close(fd)
    print("fuzz: peak RSS per command (MB): " +
          ", ".join(f"{k} {v:.0f}" for k, v in sorted(worst.items())), flush=True)
    print("fuzz: runs per exit code: " +
          ", ".join(f"{k[0]} {k[1]}: {v}" for k, v in sorted(codes.items())), flush=True)
    print(f"fuzz: {time.monotonic() - t_start:.0f} s", flush=True)


def main():
    global ARGONAUT, SOURCE_DIR
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--argonaut", required=True)
    ap.add_argument("--source-dir", required=True)
    sub = ap.add_subparsers(dest="what", required=True)
    ex = sub.add_parser("examples")
    ex.add_argument("--fast-only", action="store_true",
                    help="leave out the full simulations (demo, seek without --fast)")
    sub.add_parser("e2e")
    fz = sub.add_parser("fuzz")
    fz.add_argument("--seed", type=int, default=None)
    fz.add_argument("--runs", type=int, default=160)
    fz.add_argument("--rss-limit-mb", type=float, default=200)
    fz.add_argument("--budget-s", type=float, default=150, help="stop starting runs after this")
    a = ap.parse_args()
    ARGONAUT = os.path.abspath(a.argonaut)
    SOURCE_DIR = os.path.abspath(a.source_dir)
    if a.what == "examples":
        test_examples(SOURCE_DIR, a.fast_only)
    elif a.what == "e2e":
        test_e2e()
    else:
        seed = a.seed if a.seed is not None else int(os.environ.get("ARGONAUT_FUZZ_SEED", "9"))
        test_fuzz(seed, a.runs, a.rss_limit_mb, a.budget_s)
    if FAILURES:
        print(f"\n{len(FAILURES)} failure(s)", flush=True)
        sys.exit(1)
    print("all passed")


if __name__ == "__main__":
    main()
