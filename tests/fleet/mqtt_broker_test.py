#!/usr/bin/env python3
"""The MQTT bridge against a real broker (docs/FLEET.md, "MQTT").

Starts its own `mosquitto` bound to 127.0.0.1 on a free port with persistence on (config and
persistence folder in a temporary folder), and checks, with `argonaut fleet` as the robot:

  restart   a replayed log of N telemetry messages; the broker is SIGKILLed mid-stream and
            restarted on the same port and persistence. Two persistent QoS 1 subscribers
            (mosquitto_sub -c -i ID -q 1), both subscribed before the stream: "live" stays
            running and reconnects by itself, "late" goes away before the stream and collects its
            queued messages from the restarted broker after it. Nothing lost in either;
            duplicates (QoS 1 allows them) counted and reported.
  commands  commands published with mosquitto_pub arrive (twist, estop); a bad body is counted
            and the bridge goes on.
  will      a bridge killed with SIGKILL: its retained online topic says {"online": false,
            "reason": "lost"} (the last will).
  offline   no broker at the configured port: the bridge keeps retrying and reports it (exit 0,
            connected false, attempts counted, the events it holds counted as queued).
  config    bad fleet.mqtt keys: exit 2 and the message names the key.

  mqtt_broker_test.py --argonaut PATH [--messages N] [--rate HZ] [--only restart] [--json]
                      [--resend-window S]

Exit 0 when every check holds, 1 otherwise (each failed check printed). --json prints the
restart figures as one JSON line (tools/bench-mqtt.sh).
"""
import argparse
import getpass
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

ROBOT = "r1"
FAILS = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what, flush=True)
    if not ok:
        FAILS.append(what)
    return ok


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_port(port, timeout_s=10):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return True
        except OSError:
            time.sleep(0.05)
    return False


class Broker:
    """mosquitto on 127.0.0.1:port, persistence in dir, saved every second (autosave_interval
    1: mosquitto saves at most that often, and a SIGKILL loses what it acknowledged since; the
    bridge's resend_window_s, 5 s by default, covers that)."""

    def __init__(self, tmp, port):
        self.port = port
        self.dir = os.path.join(tmp, "broker")
        os.makedirs(self.dir, exist_ok=True)
        self.conf = os.path.join(self.dir, "mosquitto.conf")
        with open(self.conf, "w") as f:
            f.write(f"listener {port} 127.0.0.1\n"
                    "allow_anonymous true\n"
                    # as root, mosquitto would switch to user "mosquitto", which cannot write here
                    f"user {getpass.getuser()}\n"
                    "persistence true\n"
                    f"persistence_location {self.dir}/\n"
                    "autosave_interval 1\n"
                    # an offline persistent subscriber may be owed the whole stream
                    "max_queued_messages 1000000\n"
                    f"log_dest file {self.dir}/mosquitto.log\n")
        self.proc = None

    def start(self):
        self.proc = subprocess.Popen(["mosquitto", "-c", self.conf], stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        if not wait_port(self.port):
            raise RuntimeError("mosquitto did not start (see " + self.dir + "/mosquitto.log)")

    def kill(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(timeout=10)


def sub(port, out_path, client_id=None, topic=f"argonaut/{ROBOT}/#", extra=()):
    args = ["mosquitto_sub", "-h", "127.0.0.1", "-p", str(port), "-q", "1", "-v", "-t", topic]
    if client_id:
        args += ["-c", "-i", client_id]
    return subprocess.Popen(args + list(extra), stdout=open(out_path, "w"),
                            stderr=subprocess.DEVNULL)


def lines_of(path):
    with open(path, errors="replace") as f:
        return [l.rstrip("\n") for l in f if l.strip()]


def wait_for(pred, timeout_s, step_s=0.05):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(step_s)
    return pred()


def make_log(path, n, rate_hz):
    """n telemetry events at rate_hz; each one is told apart by (kind, t_s)."""
    kinds = ["odom", "bearing", "level", "heard", "status"]
    with open(path, "w") as f:
        for i in range(n):
            t = round(i / rate_hz, 6)
            k = kinds[i % len(kinds)]
            if k == "odom":
                e = {"event": "odom", "t_s": t, "x_m": i * 0.001, "y_m": 0.5, "yaw_rad": 0.1,
                     "v_m_s": 0.2, "omega_rad_s": 0.0}
            elif k == "bearing":
                e = {"event": "bearing", "t_s": t, "azimuth_deg": i % 360, "confidence": 0.9,
                     "track": 1}
            elif k == "level":
                e = {"event": "level", "t_s": t, "rms_dbfs": -40.0, "peak_dbfs": -12.0}
            elif k == "heard":
                e = {"event": "heard", "t_s": t, "from": 2, "to": 1, "text": f"msg {i}",
                     "ok": True, "for_us": True, "snr_db": 12.5, "start_s": t, "end_s": t + 0.5}
            else:
                e = {"event": "status", "t_s": t, "phase": "seek", "reason": "bearing",
                     "stopped": False, "estop": False}
            f.write(json.dumps(e) + "\n")
    return n


def received(path):
    """(kind, t_s) of each telemetry message a subscriber printed ("topic payload" lines)."""
    keys = []
    for line in lines_of(path):
        topic, _, payload = line.partition(" ")
        kind = topic.rsplit("/", 1)[-1]
        if kind in ("online",) or "/cmd/" in topic:
            continue
        try:
            j = json.loads(payload)
            keys.append((kind, j["t_s"]))
        except (ValueError, KeyError, TypeError):
            keys.append((kind, None))
    return keys


def fleet_config(tmp, port, **mqtt):
    m = {"host": "127.0.0.1", "port": port, "keepalive_s": 5, "reconnect_min_s": 0.05,
         "reconnect_max_s": 0.5}
    m.update(mqtt)
    path = os.path.join(tmp, f"fleet-{port}-{len(os.listdir(tmp))}.json")
    with open(path, "w") as f:
        json.dump({"robot": {"name": ROBOT}, "fleet": {"mqtt": m}}, f)
    return path


def summary_of(stdout):
    for line in reversed(stdout.splitlines()):
        try:
            j = json.loads(line)
        except ValueError:
            continue
        if j.get("event") == "summary":
            return j
    return None


def test_restart(a, tmp, broker, n, rate_hz, resend_window_s=None):
    port = broker.port
    log = os.path.join(tmp, "stream.jsonl")
    make_log(log, n, rate_hz)
    expected = set()
    for line in open(log):
        e = json.loads(line)
        expected.add((e["event"], e["t_s"]))
    # Both subscribers are persistent and subscribed before the stream; "late" then leaves.
    live_out, late_out = os.path.join(tmp, "live.txt"), os.path.join(tmp, "late.txt")
    live = sub(port, live_out, "test-live")
    late = sub(port, os.path.join(tmp, "late-first.txt"), "test-late")
    time.sleep(0.3)  # both subscribed
    late.terminate()
    late.wait()
    # Their sessions are in the broker's file (as a subscriber's would be, long before a crash).
    db = os.path.join(broker.dir, "mosquitto.db")
    t_sub = time.time()
    check(wait_for(lambda: os.path.exists(db) and os.path.getmtime(db) > t_sub + 0.05, 10),
          "restart: the broker saved the subscribers' sessions")

    extra = {} if resend_window_s is None else {"resend_window_s": resend_window_s}
    cfg = fleet_config(tmp, port, **extra)
    t0 = time.monotonic()
    fleet = subprocess.Popen([a, "fleet", "-c", cfg, "--replay", log, "--linger", "60"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # SIGKILL once a fifth of the stream has arrived; down for a second (events keep coming).
    wait_for(lambda: len(lines_of(live_out)) >= n // 5, 30)
    seen_at_kill = len(lines_of(live_out))
    broker.kill()
    t_kill = time.monotonic() - t0
    time.sleep(1.0)
    broker.start()
    t_up = time.monotonic() - t0
    out, err = fleet.communicate(timeout=120)
    t_fleet = time.monotonic() - t0
    s = summary_of(out)
    check(fleet.returncode == 0 and s is not None,
          f"restart: argonaut fleet exit {fleet.returncode}, a summary line" +
          ("" if s else f" (stderr: {err.strip()[:300]})"))
    m = (s or {}).get("fleet", {}).get("mqtt", {})

    # The live subscriber reconnects by itself; give it time to get what the broker owes it.
    wait_for(lambda: set(received(live_out)) >= expected, 30, 0.2)
    t_live = time.monotonic() - t0
    live.terminate()
    live.wait()
    late = sub(port, late_out, "test-late")
    wait_for(lambda: set(received(late_out)) >= expected, 30, 0.2)
    late.terminate()
    late.wait()
    t_late = time.monotonic() - t0

    figures = {"messages": n, "rate_hz": rate_hz, "seen_at_kill": seen_at_kill,
               "kill_s": round(t_kill, 3), "restart_s": round(t_up, 3),
               "fleet_done_s": round(t_fleet, 3), "live_complete_s": round(t_live, 3),
               "late_complete_s": round(t_late, 3), "bridge": m}
    for name, path in (("live", live_out), ("late", late_out)):
        got = received(path)
        unique = set(got)
        lost = expected - unique
        strange = unique - expected
        dup = len(got) - len(unique)
        figures[name] = {"received": len(got), "unique": len(unique), "lost": len(lost),
                         "duplicates": dup, "unexpected": len(strange)}
        check(not lost, f"restart: {name} subscriber lost {len(lost)} of {n}" +
              (f" (first: {sorted(lost, key=lambda k: k[1])[:3]})" if lost else ""))
        check(not strange, f"restart: {name} subscriber got {len(strange)} unexpected messages")
        print(f"      {name}: {len(got)} received, {len(unique)} unique, {dup} duplicates "
              "(QoS 1 allows them)", flush=True)
    check(m.get("published", 0) >= n and m.get("dropped") == 0 and m.get("publish_failed") == 0,
          f"restart: bridge published {m.get('published')} (>= {n}), dropped "
          f"{m.get('dropped')}, publish_failed {m.get('publish_failed')}")
    sent = m.get("published", 0) + m.get("resent", 0)
    check(m.get("acked") == sent and m.get("unacked_at_close") == 0,
          f"restart: bridge acked {m.get('acked')} of {sent} (published {m.get('published')}, "
          f"resent {m.get('resent')} after the reconnect), unacked at close "
          f"{m.get('unacked_at_close')}")
    check(m.get("reconnects", 0) >= 1 and m.get("disconnects", 0) >= 1,
          f"restart: bridge counted the broker's death ({m.get('disconnects')} disconnects, "
          f"{m.get('reconnects')} reconnects)")
    check(s is not None and s.get("queue_full") == 0 and m.get("queue_dropped") == 0,
          "restart: no event dropped at the fleet queue")
    return figures


def test_commands_and_will(a, tmp, broker):
    port = broker.port
    online_out = os.path.join(tmp, "online.txt")
    watcher = sub(port, online_out, None, f"argonaut/{ROBOT}/online")
    cfg = fleet_config(tmp, port)
    # Runs until Ctrl-C (SIGINT: exit 0 with its summary), once the commands are in.
    fleet_out = os.path.join(tmp, "commands.jsonl")
    fleet = subprocess.Popen([a, "fleet", "-c", cfg, "--seconds", "120"],
                             stdout=open(fleet_out, "w"), stderr=subprocess.PIPE, text=True)
    check(wait_for(lambda: any('"online": true' in l or '"online":true' in l
                               for l in lines_of(online_out)), 10),
          "commands: the bridge says online (retained) when connected")

    def pub(kind, body, qos="1"):
        subprocess.run(["mosquitto_pub", "-h", "127.0.0.1", "-p", str(port), "-q", qos, "-t",
                        f"argonaut/{ROBOT}/cmd/{kind}", "-m", body], check=True, timeout=10)

    pub("twist", '{"v_m_s": 0.2, "omega_rad_s": -0.1}', "0")
    pub("twist", "not json at all", "0")
    pub("goal", '{"command": "twist", "x_m": 1, "y_m": 2}', "0")  # body contradicts topic
    pub("estop", '{"engage": true}')
    wait_for(lambda: any('"estop"' in l for l in lines_of(fleet_out)), 20)
    fleet.send_signal(signal.SIGINT)
    _, err = fleet.communicate(timeout=30)
    out = "\n".join(lines_of(fleet_out))
    cmds = [json.loads(l) for l in out.splitlines() if l.startswith('{"command"')]
    s = summary_of(out) or {}
    m = s.get("fleet", {}).get("mqtt", {})
    check(fleet.returncode == 0, f"commands: exit {fleet.returncode} ({err.strip()[:200]})")
    check({"command": "twist", "v_m_s": 0.2, "omega_rad_s": -0.1, "via": "mqtt"} in cmds,
          f"commands: a twist from mosquitto_pub arrives (got {cmds})")
    check(any(c.get("command") == "estop" and c.get("engage") is True for c in cmds),
          "commands: an e-stop arrives")
    check(len(cmds) == 2 and m.get("commands") == 4 and m.get("bad_commands") == 2,
          f"commands: 2 bad bodies counted, not obeyed (commands {m.get('commands')}, "
          f"bad {m.get('bad_commands')}, printed {len(cmds)})")
    check(wait_for(lambda: any('"reason":"closed"' in l.replace(" ", "")
                               for l in lines_of(online_out)), 10),
          "commands: a clean close says offline (closed)")

    # The last will: a bridge killed outright.
    n0 = len(lines_of(online_out))
    fleet = subprocess.Popen([a, "fleet", "-c", cfg, "--seconds", "60"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    check(wait_for(lambda: any('"online":true' in l.replace(" ", "")
                               for l in lines_of(online_out)[n0:]), 10),
          "will: the second bridge is online")
    fleet.send_signal(signal.SIGKILL)
    fleet.wait()
    check(wait_for(lambda: any('"reason":"lost"' in l.replace(" ", "")
                               for l in lines_of(online_out)[n0:]), 10),
          "will: the broker publishes the last will when the bridge is SIGKILLed")
    watcher.terminate()
    watcher.wait()
    r = subprocess.run(["mosquitto_sub", "-h", "127.0.0.1", "-p", str(port), "-t",
                        f"argonaut/{ROBOT}/online", "-C", "1", "-W", "5"],
                       capture_output=True, text=True, timeout=10)
    try:
        retained = json.loads(r.stdout.strip())
    except ValueError:
        retained = {}
    check(retained.get("online") is False and retained.get("reason") == "lost",
          f"will: the retained online topic says offline (lost): {r.stdout.strip()}")


def test_offline(a, tmp):
    port = free_port()  # nothing listens there
    log = os.path.join(tmp, "small.jsonl")
    make_log(log, 50, 1000)
    cfg = fleet_config(tmp, port)
    t0 = time.monotonic()
    r = subprocess.run([a, "fleet", "-c", cfg, "--replay", log, "--seconds", "2", "--linger",
                        "0.5"], capture_output=True, text=True, timeout=30)
    dt = time.monotonic() - t0
    s = summary_of(r.stdout) or {}
    m = s.get("fleet", {}).get("mqtt", {})
    check(r.returncode == 0 and dt >= 2, f"offline: runs its time and exits 0 (exit "
          f"{r.returncode} after {dt:.1f} s; {r.stderr.strip()[:200]})")
    check(m.get("connected") is False and m.get("connect_attempts", 0) >= 3,
          f"offline: keeps retrying ({m.get('connect_attempts')} attempts)")
    check("refused" in m.get("last_error", "").lower(),
          f"offline: says why ({m.get('last_error')!r})")
    check(m.get("queued") == 51 and m.get("unacked_at_close") == 51 and m.get("acked") == 0,
          f"offline: the 50 events and the goodbye are counted as queued, not acked "
          f"(queued {m.get('queued')}, unacked at close {m.get('unacked_at_close')})")
    # A full queue is counted too.
    cfg = fleet_config(tmp, port, max_queued=16)
    r = subprocess.run([a, "fleet", "-c", cfg, "--replay", log, "--speed", "0", "--linger", "0"],
                       capture_output=True, text=True, timeout=30)
    m = (summary_of(r.stdout) or {}).get("fleet", {}).get("mqtt", {})
    check(r.returncode == 0 and m.get("dropped") == 50 - 16 and m.get("queued") == 17,
          f"offline: past max_queued 16, events are dropped and counted (dropped "
          f"{m.get('dropped')} of 50, queued {m.get('queued')})")


def make_certs(d):
    """A CA and a server certificate for 127.0.0.1 (openssl, a few seconds)."""
    def run(*args):
        subprocess.run(["openssl"] + list(args), check=True, capture_output=True, timeout=60)
    ca_key, ca, key, csr, crt = (os.path.join(d, n) for n in
                                 ("ca.key", "ca.pem", "server.key", "server.csr", "server.pem"))
    run("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", ca_key, "-out", ca,
        "-days", "2", "-subj", "/CN=argonaut test CA")
    run("req", "-newkey", "rsa:2048", "-nodes", "-keyout", key, "-out", csr, "-subj",
        "/CN=127.0.0.1")
    ext = os.path.join(d, "san.cnf")
    with open(ext, "w") as f:
        f.write("subjectAltName=IP:127.0.0.1\n")
    run("x509", "-req", "-in", csr, "-CA", ca, "-CAkey", ca_key, "-CAcreateserial", "-out", crt,
        "-days", "2", "-extfile", ext)
    return ca, crt, key


def test_tls_and_credentials(a, tmp):
    """A TLS listener that wants a user and password: the right ones connect (the bridge's
    online message arrives over TLS); a wrong password is refused, reported, and retried."""
    d = os.path.join(tmp, "tls")
    os.makedirs(d)
    ca, crt, key = make_certs(d)
    pw = os.path.join(d, "passwd")
    subprocess.run(["mosquitto_passwd", "-c", "-b", pw, "r1", "s3cret"], check=True,
                   capture_output=True, timeout=30)
    port = free_port()
    conf = os.path.join(d, "mosquitto.conf")
    with open(conf, "w") as f:
        f.write(f"listener {port} 127.0.0.1\nallow_anonymous false\npassword_file {pw}\n"
                f"user {getpass.getuser()}\ncafile {ca}\ncertfile {crt}\nkeyfile {key}\n")
    broker = subprocess.Popen(["mosquitto", "-c", conf], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    try:
        if not check(wait_port(port), "tls: a TLS broker with a password file starts"):
            return
        out = os.path.join(d, "online.txt")
        watcher = sub(port, out, None, f"argonaut/{ROBOT}/online",
                      ["--cafile", ca, "-u", "r1", "-P", "s3cret"])
        cfg = fleet_config(tmp, port, username="r1", password="s3cret", cafile=ca)
        r = subprocess.run([a, "fleet", "-c", cfg, "--seconds", "2", "--linger", "2"],
                           capture_output=True, text=True, timeout=60)
        m = (summary_of(r.stdout) or {}).get("fleet", {}).get("mqtt", {})
        check(r.returncode == 0 and m.get("connects") == 1 and
              m.get("endpoint", "").startswith("mqtts://") and m.get("unacked_at_close") == 0,
              f"tls: user and password over TLS connect (connects {m.get('connects')}, "
              f"endpoint {m.get('endpoint')}, error {m.get('last_error')!r})")
        check(wait_for(lambda: any('"online":true' in l.replace(" ", "") for l in lines_of(out)),
                       10), "tls: its online message arrives over TLS")
        watcher.terminate()
        watcher.wait()
        cfg = fleet_config(tmp, port, username="r1", password="wrong", cafile=ca)
        r = subprocess.run([a, "fleet", "-c", cfg, "--seconds", "2", "--linger", "0"],
                           capture_output=True, text=True, timeout=60)
        m = (summary_of(r.stdout) or {}).get("fleet", {}).get("mqtt", {})
        check(r.returncode == 0 and m.get("connects") == 0 and m.get("connect_attempts", 0) >= 2
              and "not authorised" in m.get("last_error", ""),
              f"tls: a wrong password is refused, reported and retried (attempts "
              f"{m.get('connect_attempts')}, error {m.get('last_error')!r})")
    finally:
        broker.terminate()
        broker.wait(timeout=10)


def test_config(a, tmp):
    cases = [({"port": 70000}, "fleet.mqtt.port"),
             ({"port": "1883"}, "fleet.mqtt.port"),
             ({"hots": "x"}, "fleet.mqtt.hots"),
             ({"password": "secret"}, "fleet.mqtt.password"),
             ({"topic_prefix": "a/#"}, "fleet.mqtt.topic_prefix"),
             ({"max_queued": 0}, "fleet.mqtt.max_queued"),
             ({"max_queued": 70000}, "fleet.mqtt.max_queued"),
             ({"resend_window_s": -1}, "fleet.mqtt.resend_window_s"),
             ({"certfile": "c.pem"}, "fleet.mqtt.keyfile"),
             ({"reconnect_min_s": 2, "reconnect_max_s": 1}, "fleet.mqtt.reconnect_max_s"),
             ({"keepalive_s": 1}, "fleet.mqtt.keepalive_s")]
    for mqtt, key in cases:
        path = os.path.join(tmp, "bad.json")
        with open(path, "w") as f:
            json.dump({"robot": {"name": ROBOT}, "fleet": {"mqtt": mqtt}}, f)
        r = subprocess.run([a, "fleet", "-c", path, "--seconds", "1"], capture_output=True,
                           text=True, timeout=30)
        check(r.returncode == 2 and key in r.stderr,
              f"config: {json.dumps(mqtt)} -> exit {r.returncode}, names {key}: "
              f"{r.stderr.strip()[:160]}")
    # A TLS file that cannot be read: the bridge cannot start (exit 1, says which).
    path = fleet_config(tmp, free_port(), cafile=os.path.join(tmp, "no-such-ca.pem"))
    r = subprocess.run([a, "fleet", "-c", path, "--seconds", "1"], capture_output=True,
                       text=True, timeout=30)
    check(r.returncode == 1 and "TLS" in r.stderr,
          f"config: a missing cafile -> exit {r.returncode}: {r.stderr.strip()[:160]}")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--argonaut", required=True)
    p.add_argument("--messages", type=int, default=3000)
    p.add_argument("--rate", type=float, default=1000, help="replay rate, messages/s")
    p.add_argument("--only", choices=["restart"], default=None)
    p.add_argument("--json", action="store_true")
    p.add_argument("--resend-window", type=float, default=None,
                   help="fleet.mqtt.resend_window_s (default: the bridge's; 0 shows the loss "
                        "the window prevents)")
    o = p.parse_args()
    for tool in ("mosquitto", "mosquitto_sub", "mosquitto_pub"):
        if not shutil.which(tool) and not os.path.exists("/usr/sbin/" + tool):
            print(f"FAIL  {tool} is not installed (tools/install-deps.sh)")
            return 1
    os.environ["PATH"] += ":/usr/sbin"
    tmp = tempfile.mkdtemp(prefix="argonaut-mqtt-")
    broker = Broker(tmp, free_port())
    try:
        broker.start()
        figures = test_restart(o.argonaut, tmp, broker, o.messages, o.rate, o.resend_window)
        if o.only != "restart":
            test_commands_and_will(o.argonaut, tmp, broker)
            test_offline(o.argonaut, tmp)
            test_tls_and_credentials(o.argonaut, tmp)
            test_config(o.argonaut, tmp)
        if o.json:
            print(json.dumps(figures), flush=True)
    finally:
        broker.stop()
        if not FAILS:
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            print("kept " + tmp + " for a look")
    print(f"{len(FAILS)} failed" if FAILS else "all checks hold")
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
