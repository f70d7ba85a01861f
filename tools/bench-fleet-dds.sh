#!/usr/bin/env bash
# Fleet on one machine (issue 11's target; docs/FLEET.md "DDS", docs/PERFORMANCE.md): N bridge
# processes (`argonaut fleet`, fed a recorded event log, no hearing pipeline) on one DDS domain,
# each publishing bearings and odometry at RATE Hz and subscribing to every other's bearings,
# reliable QoS with a keep-last history deep enough for the run. Reports: samples received vs
# published (every one must arrive), the latency of the peers' bearings (header stamp to arrival,
# the worst process's p99), each process's peak RSS and CPU share while publishing.
# Loopback only (tests/fleet/dds_loopback_config.sh). Not in CI.
#   bash tools/bench-fleet-dds.sh [build/release/tools/argonaut/argonaut] [N=20] [SECONDS=30] [RATE=50]
# Targets: every sample received, p99 <= 5 ms, RSS <= 30 MB and CPU <= 5 % of a core per process.
set -euo pipefail
cd "$(dirname "$0")/.."
argonaut=$(realpath "${1:-build/release/tools/argonaut/argonaut}")
n=${2:-20} seconds=${3:-30} rate=${4:-50}
domain=213  # the bench's own domain (tests: 211, 212)
# Cyclone binds its receive sockets to the wildcard address: the tests' LD_PRELOAD keeps them on
# 127.0.0.1 (tests/fleet/loopback_bind.c; built with the integration tests).
shim=$(realpath "${SHIM:-$(dirname "$argonaut")/../../tests/fleet/libfleet_loopback_bind.so}")
out=$(mktemp -d /tmp/bench-fleet-dds.XXXXXX)
bash tests/fleet/dds_loopback_config.sh "$n" > "$out/cyclone.xml"
warmup=5 tail_s=3  # discovery before the first sample; listening after the last

python3 - "$out" "$n" "$seconds" "$rate" "$domain" "$warmup" "$tail_s" <<'EOF'
import json, sys
out, n, seconds, rate, domain, warmup, tail_s = sys.argv[1], *map(float, sys.argv[2:])
n = int(n)
with open(f"{out}/log.jsonl", "w") as f:
    f.write('{"event":"note","t_s":0}\n')
    steps = int(seconds * rate)
    for i in range(steps):
        t = warmup + i / rate
        f.write(json.dumps({"event": "bearing", "t_s": t, "azimuth_deg": (i * 7) % 360 - 180,
                            "confidence": 0.8, "track": i % 5}) + "\n")
        f.write(json.dumps({"event": "odom", "t_s": t, "x_m": 0.01 * i, "y_m": 0.0,
                            "yaw_rad": 0.001 * i, "v_m_s": 0.5, "omega_rad_s": 0.05}) + "\n")
    f.write(json.dumps({"event": "note", "t_s": warmup + seconds + tail_s}) + "\n")
# History deep enough that a keep-last reader never overwrites an unread sample.
depth = int(rate * 2)
for k in range(n):
    peers = [f"/r{j}" for j in range(n) if j != k]
    cfg = {"robot": {"name": f"r{k}"},
           "fleet": {"dds": {"domain_id": int(domain), "namespace": f"/r{k}", "peers": peers,
                             "history_depth": depth,
                             "cyclone_config": f"file://{out}/cyclone.xml"}}}
    json.dump(cfg, open(f"{out}/r{k}.json", "w"))
EOF

echo "load before: $(cat /proc/loadavg)"
pids=()
for k in $(seq 0 $((n - 1))); do
  LD_PRELOAD=$shim "$argonaut" fleet -c "$out/r$k.json" --replay "$out/log.jsonl" \
    > "$out/r$k.out" 2> "$out/r$k.err" &
  pids+=($!)
done

# Each process's CPU ticks at the start and end of the publishing window, and its peak RSS.
python3 - "$out" "$warmup" "$seconds" "${pids[@]}" <<'EOF'
import json, os, sys, time
out, warmup, seconds, pids = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4:]
hz = os.sysconf("SC_CLK_TCK")
def ticks(p):
    try:
        f = open(f"/proc/{p}/stat").read().rsplit(")", 1)[1].split()
    except FileNotFoundError:
        sys.exit(f"process {p} exited before the end of the publishing window (see its .err)")
    return int(f[11]) + int(f[12])
def hwm_kb(p):
    for l in open(f"/proc/{p}/status"):
        if l.startswith("VmHWM:"):
            return int(l.split()[1])
    return 0
t0 = time.monotonic()
time.sleep(warmup + 0.5)
a = {p: ticks(p) for p in pids}
ta = time.monotonic()
time.sleep(seconds - 1.0)
b = {p: ticks(p) for p in pids}
tb = time.monotonic()
print(f"monitor: window {ta - t0:.2f}..{tb - t0:.2f} s after the start", flush=True)
rss = {p: hwm_kb(p) for p in pids}
# The network rule: every inet socket of every process on 127.0.0.1.
inodes = {}
for proto in ("udp", "udp6", "tcp", "tcp6"):
    for l in open("/proc/net/" + proto).read().splitlines()[1:]:
        f = l.split()
        inodes[f[9]] = f[1].split(":")[0]
not_lo = 0
for p in pids:
    for fd in os.listdir(f"/proc/{p}/fd"):
        try:
            t = os.readlink(f"/proc/{p}/fd/{fd}")
        except OSError:
            continue
        if t.startswith("socket:[") and t[8:-1] in inodes:
            not_lo += inodes[t[8:-1]] not in ("0100007F", "00000000000000000000000001000000")
print(f"sockets not on 127.0.0.1: {not_lo}")
res = {p: {"cpu_pct": 100.0 * (b[p] - a[p]) / hz / (tb - ta), "rss_peak_mb": rss[p] / 1024}
       for p in pids}
json.dump(res, open(f"{out}/proc.json", "w"))
EOF
for p in "${pids[@]}"; do wait "$p"; done
echo "load after:  $(cat /proc/loadavg)"

python3 - "$out" "$n" "$seconds" "$rate" "${pids[@]}" <<'EOF'
import json, sys
out, n, seconds, rate, pids = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5:]
proc = json.load(open(f"{out}/proc.json"))
s = {}
for k in range(n):
    line = [json.loads(l) for l in open(f"{out}/r{k}.out") if '"summary"' in l][-1]
    s[f"/r{k}"] = line["fleet"]["dds"]
want = int(seconds * rate)
missing = 0
for ns, c in s.items():
    assert c["published"]["bearing"] == want and c["published"]["odom"] == want, (ns, c["published"])
    for peer, got in c["peer_bearings"].items():
        missing += s[peer]["published"]["bearing"] - got
lat = [c["peer_latency"] for c in s.values()]
received = sum(l["count"] for l in lat)
cpu = [proc[p]["cpu_pct"] for p in pids]
rss = [proc[p]["rss_peak_mb"] for p in pids]
lost = sum(c["peer_samples_lost"] for c in s.values())
drops = sum(c["queue_dropped"] + c["publish_errors"] for c in s.values())
print(f"processes {n}, {seconds:g} s at {rate:g} Hz: bearings+odom published per process {2 * want}")
print(f"peer bearings received {received} of {n * (n - 1) * want}, missing {missing}, "
      f"lost (Cyclone) {lost}, queue drops/errors {drops}")
print(f"latency p50 median over processes {sorted(l['p50_ms'] for l in lat)[n // 2]:.3f} ms, "
      f"p99 worst process {max(l['p99_ms'] for l in lat):.3f} ms, max {max(l['max_ms'] for l in lat):.3f} ms")
print(f"RSS peak per process: max {max(rss):.1f} MB, min {min(rss):.1f} MB")
print(f"CPU per process while publishing: max {max(cpu):.2f} %, mean {sum(cpu) / n:.2f} % of a core")
ok = missing == 0 and lost == 0 and max(l["p99_ms"] for l in lat) <= 5 and max(rss) <= 30 and max(cpu) <= 5
print("targets:", "met" if ok else "MISSED")
EOF
echo "(files in $out)"
