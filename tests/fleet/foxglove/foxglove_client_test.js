// The Foxglove bridge against the real client: @foxglove/ws-protocol's FoxgloveClient (what
// Foxglove itself speaks) and raw `ws` sockets, against `argonaut fleet` fed events on its
// standard input (--replay - --speed 0), so the test decides when each event exists and waits
// for what it sent instead of sleeping.
//   node foxglove_client_test.js ARGONAUT WORK_DIR
//   node foxglove_client_test.js ARGONAUT WORK_DIR --bench N   # docs/PERFORMANCE.md's figure
// Exit 0 when every check holds, 1 with the failed check on stderr.
"use strict";

const assert = require("node:assert/strict");
const { spawn } = require("node:child_process");
const fs = require("node:fs");
const http = require("node:http");
const net = require("node:net");
const path = require("node:path");
const readline = require("node:readline");
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

const [argonaut, workDir, benchFlag, benchN] = process.argv.slice(2);
if (!argonaut || !workDir) {
  console.error("usage: node foxglove_client_test.js ARGONAUT WORK_DIR");
  process.exit(2);
}
fs.mkdirSync(workDir, { recursive: true });
const WAIT_MS = 30000;  // any single wait; the whole test takes a few seconds
const SUB = FoxgloveClient.SUPPORTED_SUBPROTOCOL;

const CHANNELS = {
  "/tf": "foxglove.FrameTransform",
  "/pose": "foxglove.PoseInFrame",
  "/odom": "argonaut.Odometry",
  "/path": "foxglove.PosesInFrame",
  "/bearings": "foxglove.SceneUpdate",
  "/bearing": "argonaut.Bearing",
  "/log": "foxglove.Log",
  "/heard": "argonaut.HeardMessage",
  "/status": "argonaut.Status",
  "/audio_level": "argonaut.AudioLevel",
};

function log(...a) { console.log("foxglove_client_test:", ...a); }

/** Resolves when pred() holds (checked on every event loop turn), rejects after WAIT_MS. */
function until(what, pred, ms = WAIT_MS) {
  return new Promise((resolve, reject) => {
    const t0 = Date.now();
    const tick = () => {
      let v;
      try { v = pred(); } catch (e) { reject(e); return; }
      if (v) { resolve(v); return; }
      if (Date.now() - t0 > ms) { reject(new Error(`timed out after ${ms} ms waiting for ${what}`)); return; }
      setTimeout(tick, 2);
    };
    tick();
  });
}

// ---------- the events (the odometry and so on are functions of t, so every payload is checked)
const odom = (t) => ({ event: "odom", t_s: t, x_m: 0.1 * t, y_m: -0.05 * t, yaw_rad: 0.2 * t,
  v_m_s: 0.1, omega_rad_s: 0.2 });
const bearing = (t, i) => ({ event: "bearing", t_s: t, azimuth_deg: (i * 7) % 360 - 180,
  confidence: 0.25 + (i % 3) * 0.25, track: i % 3 });
const heard = (t, i) => ({ event: "heard", t_s: t, from: 3, to: 0, text: `msg ${i}`, ok: i % 5 !== 0,
  for_us: true, snr_db: 12.5, start_s: t - 0.5, end_s: t });
const pathEv = (t, n) => ({ event: "path", t_s: t,
  poses: Array.from({ length: n }, (_, k) => [k * 0.1, k * 0.05, k * 0.01]) });
const status = (t) => ({ event: "status", t_s: t, phase: "seek", reason: "", stopped: false, estop: false });
const level = (t) => ({ event: "level", t_s: t, rms_dbfs: -30 - (t % 1), peak_dbfs: -12 });

/** One batch: n events of each kind at t0, t0 + dt, ... */
function batch(t0, n) {
  const ev = [];
  for (let i = 0; i < n; ++i) {
    const t = t0 + i * 0.01;
    ev.push(odom(t), bearing(t, i), heard(t, i), pathEv(t, 3), status(t), level(t));
  }
  return ev;
}

// ---------- argonaut fleet
function startFleet(name, foxglove) {
  const cfg = path.join(workDir, `${name}.json`);
  fs.writeFileSync(cfg, JSON.stringify({ robot: { name: "r1" }, fleet: { foxglove } }));
  const proc = spawn(argonaut, ["fleet", "-c", cfg, "--replay", "-", "--speed", "0", "--linger", "2"],
    { stdio: ["pipe", "pipe", "pipe"] });
  const f = { proc, url: null, stdout: [], stderr: "", exit: null };
  readline.createInterface({ input: proc.stdout }).on("line", (l) => f.stdout.push(JSON.parse(l)));
  proc.stderr.on("data", (d) => {
    f.stderr += d;
    const m = /serving (ws:\/\/\S+)/.exec(f.stderr);
    if (m) f.url = m[1];
  });
  proc.on("close", (code, signal) => { f.exit = { code, signal }; });  // after its output
  f.send = (events) => new Promise((resolve) => {
    const text = events.map((e) => JSON.stringify(e)).join("\n") + "\n";
    if (proc.stdin.write(text)) resolve(); else proc.stdin.once("drain", resolve);
  });
  f.finish = async () => {
    proc.stdin.end();
    await until(`${name}: argonaut fleet to exit`, () => f.exit);
    assert.equal(f.exit.code, 0, `${name}: argonaut fleet exit ${JSON.stringify(f.exit)}: ${f.stderr}`);
    const s = f.stdout.find((l) => l.event === "summary");
    assert.ok(s, `${name}: no summary line`);
    return s;
  };
  return f;
}

// ---------- clients
/** A FoxgloveClient that records everything it gets. */
function client(url, name) {
  const c = { name, info: null, channels: null, msgs: [], statuses: [], errors: [], closed: null, subs: new Map() };
  c.fc = new FoxgloveClient({ ws: new WebSocket(url, [SUB]) });
  c.fc.on("serverInfo", (i) => { c.info = i; });
  c.fc.on("advertise", (ch) => { c.channels = ch; });
  c.fc.on("status", (s) => c.statuses.push(s));
  c.fc.on("error", (e) => c.errors.push(e));
  c.fc.on("close", (e) => { c.closed = e; });
  c.fc.on("message", (m) => {
    c.lastAt = process.hrtime.bigint();
    if (c.firstAt === undefined) c.firstAt = c.lastAt;
    const text = Buffer.from(m.data.buffer, m.data.byteOffset, m.data.byteLength).toString("utf8");
    c.msgs.push({ sub: m.subscriptionId, topic: c.subs.get(m.subscriptionId), ts: m.timestamp,
      text, json: JSON.parse(text) });
  });
  c.ready = () => until(`${name}: serverInfo and advertise`, () => c.info && c.channels);
  c.subscribe = (topic) => {
    const ch = c.channels.find((x) => x.topic === topic);
    assert.ok(ch, `${name}: ${topic} is advertised`);
    const id = c.fc.subscribe(ch.id);
    c.subs.set(id, topic);
    return id;
  };
  c.on = (topic) => c.msgs.filter((m) => m.topic === topic);
  return c;
}

const stampNs = (ts) => BigInt(ts.sec) * 1000000000n + BigInt(ts.nsec);
const near = (a, b, what, tol = 1e-9) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b}`);

/** Every message of `c` from batch [t0, n) checked against the events that made it. */
function checkBatch(c, t0, n, offset) {
  const inBatch = (topic) => c.on(topic).filter((m) => {
    const t = Number(m.ts - offset) / 1e9;
    return t >= t0 - 1e-6 && t <= t0 + (n - 1) * 0.01 + 1e-6;
  });
  for (const topic of Object.keys(CHANNELS)) {
    const ms = inBatch(topic);
    assert.equal(ms.length, n, `${c.name}: ${topic}: ${ms.length} messages of batch ${t0}, expected ${n}`);
    ms.forEach((m, i) => {
      const t = t0 + i * 0.01;
      const p = m.json;
      // The header's receive time and the payload's timestamp are one stamp: the robot's t_s
      // on the wall clock, the offset fixed at the first event.
      const tsField = topic === "/bearings" ? p.entities[0].timestamp : p.timestamp;
      assert.equal(stampNs(tsField), m.ts, `${topic}: payload timestamp = messageData timestamp`);
      const dt = Number(m.ts - offset - BigInt(Math.round(t * 1e9)));
      assert.ok(Math.abs(dt) <= 1, `${topic}: stamp off by ${dt} ns at t ${t}`);
      if (p.t_s !== undefined) near(p.t_s, t, `${topic} t_s`);
      const o = odom(t);
      switch (topic) {
        case "/tf":
          assert.equal(p.parent_frame_id, "odom"); assert.equal(p.child_frame_id, "base_link");
          near(p.translation.x, o.x_m, "tf x"); near(p.translation.y, o.y_m, "tf y");
          near(p.rotation.z, Math.sin(o.yaw_rad / 2), "tf qz"); near(p.rotation.w, Math.cos(o.yaw_rad / 2), "tf qw");
          break;
        case "/pose":
          assert.equal(p.frame_id, "odom");
          near(p.pose.position.x, o.x_m, "pose x"); near(p.pose.position.y, o.y_m, "pose y");
          near(p.pose.orientation.z, Math.sin(o.yaw_rad / 2), "pose qz");
          near(p.pose.orientation.w, Math.cos(o.yaw_rad / 2), "pose qw");
          break;
        case "/odom":
          for (const k of ["x_m", "y_m", "yaw_rad", "v_m_s", "omega_rad_s"]) near(p[k], o[k], `odom ${k}`);
          break;
        case "/path":
          assert.equal(p.frame_id, "odom"); assert.equal(p.poses.length, 3);
          near(p.poses[2].position.x, 0.2, "path x"); near(p.poses[2].position.y, 0.1, "path y");
          break;
        case "/bearings": {
          const b = bearing(t, i), e = p.entities[0];
          assert.equal(e.frame_id, "base_link"); assert.equal(e.id, `track-${b.track}`);
          const a = e.arrows[0].pose.orientation;
          near(2 * Math.atan2(a.z, a.w), b.azimuth_deg * Math.PI / 180, "arrow azimuth", 1e-9);
          near(e.arrows[0].color.a, 0.3 + 0.7 * b.confidence, "arrow alpha");
          break;
        }
        case "/bearing": {
          const b = bearing(t, i);
          near(p.azimuth_deg, b.azimuth_deg, "azimuth"); near(p.confidence, b.confidence, "confidence");
          assert.equal(p.track, b.track);
          break;
        }
        case "/log": {
          const h = heard(t, i);
          assert.equal(p.level, h.ok ? 2 : 3);
          assert.ok(p.message.includes(`"${h.text}"`) && p.message.startsWith("from 3 to 0"), p.message);
          assert.equal(p.name, "argonaut/r1");
          break;
        }
        case "/heard": {
          const h = heard(t, i);
          assert.equal(p.text, h.text); assert.equal(p.ok, h.ok); assert.equal(p.from, 3);
          near(p.snr_db, 12.5, "snr");
          break;
        }
        case "/status": assert.equal(p.phase, "seek"); assert.equal(p.stopped, false); break;
        case "/audio_level": near(p.rms_dbfs, level(t).rms_dbfs, "rms"); near(p.peak_dbfs, -12, "peak"); break;
        default: assert.fail(topic);
      }
    });
  }
}

/** Sends `events` and waits until client c has the message of the last one (a client's messages
 * arrive in the order the events were published, so everything before it is in too). */
async function sendAndWait(fleet, c, events) {
  const last = events[events.length - 1];
  const topic = { odom: "/odom", level: "/audio_level", status: "/status" }[last.event];
  await fleet.send(events);
  await until(`${c.name}: ${topic} at t ${last.t_s}`, () => c.on(topic).some((m) => m.json.t_s === last.t_s));
}

/** A raw WebSocket; resolves with what the server answered. */
function rawWs(url, protocols) {
  return new Promise((resolve) => {
    const ws = new WebSocket(url, protocols);
    const r = { ws, texts: [], binaries: 0, closeCode: null, closeReason: null, httpStatus: null, httpBody: "" };
    ws.on("unexpected-response", (_req, res) => {
      r.httpStatus = res.statusCode;
      res.on("data", (d) => { r.httpBody += d; });
      res.on("end", () => resolve(r));
    });
    ws.on("error", () => {});
    ws.on("open", () => resolve(r));
    ws.on("message", (d, isBinary) => {
      if (isBinary) ++r.binaries; else r.texts.push(JSON.parse(d.toString()));
    });
    ws.on("close", (code, reason) => { r.closeCode = code; r.closeReason = reason.toString(); });
  });
}

async function protocolRun() {
  const fleet = startFleet("protocol", { port: 0, max_clients: 3, client_publish: true,
    client_queue_messages: 65536 });
  await until("argonaut fleet to print its endpoint", () => f_url(fleet));
  assert.match(fleet.url, /^ws:\/\/127\.0\.0\.1:\d+$/, "bound to loopback, an ephemeral port");
  log("server at", fleet.url);

  // serverInfo and the advertised channels, as Foxglove sees them.
  const a = client(fleet.url, "A");
  await a.ready();
  assert.equal(a.info.name, "argonaut r1");
  assert.deepEqual(a.info.capabilities, ["clientPublish"]);
  assert.deepEqual(a.info.supportedEncodings, ["json"]);
  assert.equal(a.channels.length, Object.keys(CHANNELS).length);
  for (const ch of a.channels) {
    assert.equal(ch.schemaName, CHANNELS[ch.topic], `${ch.topic}'s schema`);
    assert.equal(ch.encoding, "json");
    assert.equal(ch.schemaEncoding, "jsonschema");
    const schema = JSON.parse(ch.schema);
    assert.equal(schema.title, ch.schemaName);
    assert.equal(schema.type, "object");
    assert.ok(schema.properties && (schema.properties.timestamp || ch.topic === "/bearings"));
  }
  for (const topic of Object.keys(CHANNELS)) a.subscribe(topic);

  // A second client at once, on the pose only.
  const b = client(fleet.url, "B");
  await b.ready();
  b.subscribe("/pose");

  // Both subscribed: odometry until each has a pose (the subscriptions are then in place).
  let t = 0;
  for (;;) {
    await fleet.send([odom(t)]);
    t += 0.001;
    try {
      await until("a pose on A and B", () => a.on("/pose").length && b.on("/pose").length, 200);
      break;
    } catch (e) { if (t > 1) throw e; }
  }
  const first = a.on("/odom")[0];
  const offset = first.ts - BigInt(Math.round(first.json.t_s * 1e9));

  // Batch 1: every kind of event, every channel's payload and stamp checked, on both clients.
  await sendAndWait(fleet, a, batch(10, 40));
  await until("B: batch 1's last pose", () => b.on("/pose").some((m) => Math.abs(m.json.pose.position.x - odom(10.39).x_m) < 1e-12));
  checkBatch(a, 10, 40, offset);
  const bPoses = b.on("/pose").filter((m) => m.ts - offset >= 10000000000n - 1000n);
  const aPoses = a.on("/pose").filter((m) => m.ts - offset >= 10000000000n - 1000n);
  assert.equal(bPoses.length, 40, "B: every pose of batch 1");
  assert.deepEqual(bPoses.map((m) => m.text), aPoses.map((m) => m.text), "B's poses are A's");
  assert.ok(b.msgs.every((m) => m.topic === "/pose"), "B gets only what it subscribed to");
  log("batch 1: 10 channels x 40 messages checked on A, 40 poses on B");

  // A second server on the same port fails to start (exit 1, naming the address); a bind
  // address that is not one is a config error (exit 2, naming the key).
  const port = Number(new URL(fleet.url).port);
  const taken = startFleet("taken", { port });
  await until("the second server to exit", () => taken.exit);
  assert.equal(taken.exit.code, 1);
  assert.match(taken.stderr, new RegExp(`fleet\\.foxglove: cannot listen on 127\\.0\\.0\\.1:${port}: Address already in use`));
  const badBind = startFleet("bad-bind", { bind: "robot.local" });
  await until("the misconfigured server to exit", () => badBind.exit);
  assert.equal(badBind.exit.code, 2);
  assert.match(badBind.stderr, /fleet\.foxglove\.bind: must be an IPv4 or IPv6 address/);
  log("port taken: exit 1; bind \"robot.local\": exit 2");

  // Garbage from other clients while A and B listen.
  const tcp = await new Promise((resolve) => {
    const s = net.connect(Number(new URL(fleet.url).port), "127.0.0.1", () => {
      s.write(Buffer.from([0x16, 0x03, 0x01, 0x00, 0xff, 0x00, 0x0d, 0x0a, 0x0d, 0x0a, 0xde, 0xad]));
    });
    let got = "";
    s.on("data", (d) => { got += d; });
    s.on("error", () => {});
    s.on("close", () => resolve(got));
  });
  log("raw TCP garbage: closed by the server", tcp.length ? `(answer ${JSON.stringify(tcp.slice(0, 40))})` : "");
  const plain = await new Promise((resolve, reject) => {
    http.get(fleet.url.replace("ws:", "http:") + "/", (res) => {
      let body = ""; res.on("data", (d) => { body += d; }); res.on("end", () => resolve({ code: res.statusCode, body }));
    }).on("error", reject);
  });
  assert.equal(plain.code, 400);
  assert.match(plain.body, /Foxglove WebSocket server.*foxglove\.websocket\.v1/);
  const other = await rawWs(fleet.url, ["other.protocol.v2"]);
  assert.equal(other.httpStatus, 400, "another subprotocol is refused");
  assert.match(other.httpBody, /must be foxglove\.websocket\.v1 \(offered: "other\.protocol\.v2"\)/);
  const none = await rawWs(fleet.url, []);
  assert.equal(none.httpStatus, 400, "no subprotocol is refused");
  log("plain HTTP, another subprotocol, no subprotocol: HTTP 400 with the reason");

  const g = await rawWs(fleet.url, [SUB]);
  assert.equal(g.ws.protocol, SUB);
  const junk = ["not json", "[1,2]", '{"op":"fly"}', '{"op":"subscribe","subscriptions":[{"id":1,"channelId":999}]}',
    '{"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]}', '{"op":"unsubscribe","subscriptionIds":[42]}'];
  for (const j of junk) g.ws.send(j);
  g.ws.send(Buffer.from([0x7f, 1, 2, 3]));
  g.ws.send(Buffer.from([0x01, 9, 0, 0, 0, 0x7b, 0x7d]));  // message data on a channel never advertised
  await until("a status for each bad message", () => g.texts.filter((x) => x.op === "status").length === junk.length + 2);
  assert.equal(g.texts[0].op, "serverInfo");
  assert.ok(g.texts.filter((x) => x.op === "status").every((s) => s.level === 2 && s.message.length > 0));
  log("bad messages each answered:", g.texts.filter((x) => x.op === "status").map((s) => s.message).slice(2, 4).join(" | "));
  g.ws.send(Buffer.alloc(70 * 1024, 0x41));  // above the 64 KiB a client may send
  await until("the oversized client closed", () => g.closeCode !== null);
  assert.equal(g.closeCode, 1009, "message too big");
  const h = await rawWs(fleet.url, [SUB]);
  for (let i = 0; i < 120; ++i) h.ws.send("x");
  await until("the flooding client closed", () => h.closeCode !== null);
  assert.equal(h.closeCode, 1008);
  assert.equal(h.closeReason, "too many bad messages");
  log("oversized message: closed 1009; 100 bad messages: closed 1008");

  // A was not disturbed: batch 2 arrives whole.
  await sendAndWait(fleet, a, batch(20, 40));
  checkBatch(a, 20, 40, offset);
  assert.equal(a.errors.length, 0, `A's client errors: ${a.errors}`);
  assert.equal(a.statuses.length, 0, "A got no status");
  log("batch 2 after the garbage: whole on A");

  // Unsubscribe: once the new subscription's first message is in, nothing more on the old one
  // (the server handles a client's messages in order and writes each client's queue in order).
  const oldOdom = [...a.subs].find(([, tp]) => tp === "/odom")[0];
  a.fc.unsubscribe(oldOdom);
  const newOdom = a.subscribe("/odom");
  t = 30;
  for (;;) {
    await fleet.send([odom(t)]);
    t += 0.001;
    try { await until("the new /odom subscription", () => a.msgs.some((m) => m.sub === newOdom), 200); break; }
    catch (e) { if (t > 31) throw e; }
  }
  const cut = a.msgs.findIndex((m) => m.sub === newOdom);
  await sendAndWait(fleet, a, batch(40, 40));
  assert.equal(a.msgs.slice(cut).filter((m) => m.sub === oldOdom).length, 0, "nothing after unsubscribe");
  checkBatch(a, 40, 40, offset);
  log("unsubscribe: the old subscription stopped, the new one has all of batch 3");

  // clientPublish: a teleop Twist, an e-stop, and a topic the robot does not take.
  const c = client(fleet.url, "C");
  await c.ready();
  const vel = c.fc.advertise({ topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/msg/Twist" });
  const cmd = c.fc.advertise({ topic: "/command", encoding: "json", schemaName: "argonaut.Command" });
  c.fc.advertise({ topic: "/launch", encoding: "json", schemaName: "std_msgs/String" });
  const enc = (o) => new TextEncoder().encode(JSON.stringify(o));
  c.fc.sendMessage(vel, enc({ linear: { x: 0.25, y: 0, z: 0 }, angular: { x: 0, y: 0, z: -0.5 } }));
  c.fc.sendMessage(cmd, enc({ command: "estop", engage: true }));
  c.fc.sendMessage(vel, enc({ linear: { x: "fast" }, angular: {} }));
  await until("the commands printed", () => fleet.stdout.filter((l) => l.command).length >= 2);
  const cmds = fleet.stdout.filter((l) => l.command);
  assert.deepEqual(cmds[0], { command: "twist", v_m_s: 0.25, omega_rad_s: -0.5, via: "foxglove" });
  assert.deepEqual(cmds[1], { command: "estop", engage: true, via: "foxglove" });
  await until("statuses for /launch and the bad twist", () => c.statuses.length >= 2);
  assert.match(c.statuses[0].message, /\/launch: not accepted/);
  assert.match(c.statuses[1].message, /\/cmd_vel: linear.x and angular.z must be finite numbers/);
  log("clientPublish: twist and e-stop reached the robot; /launch and a bad twist refused");

  // max_clients 3: A, B, C are in, a fourth is refused.
  const d = await rawWs(fleet.url, [SUB]);
  assert.equal(d.httpStatus, 503);
  assert.match(d.httpBody, /too many Foxglove clients \(max_clients 3\)/);
  b.fc.close();
  await until("B closed", () => b.closed);
  // B's slot is free once the server has handled its close, which may be just after B saw it.
  let refusedAfterB = 0;
  for (;;) {
    const probe = await rawWs(fleet.url, [SUB]);
    if (probe.httpStatus === null) { probe.ws.close(); await until("probe closed", () => probe.closeCode !== null); break; }
    assert.equal(probe.httpStatus, 503);
    assert.ok(++refusedAfterB < 50, "B's slot never came free");
    await new Promise((r) => setTimeout(r, 20));
  }
  const e = client(fleet.url, "E");
  await e.ready();
  log("max_clients: a fourth client refused (503); after one left, a new one is in");

  for (const x of [a, c, e]) x.fc.close();
  await until("A, C, E closed", () => a.closed && c.closed && e.closed);
  const s = await fleet.finish();
  const fx = s.fleet.foxglove;
  log("summary", JSON.stringify(fx));
  assert.equal(fx.endpoint, fleet.url);
  assert.equal(fx.clients, 0);
  assert.equal(fx.clients_accepted, 7);  // A B g h C probe E
  // TCP garbage, plain HTTP, another and no subprotocol, max_clients (and any retry above).
  assert.equal(fx.clients_refused, 5 + refusedAfterB);
  assert.equal(fx.bad_client_messages, junk.length + 2 + 100 + 2);
  assert.equal(fx.commands, 2);
  assert.equal(fx.messages_dropped, 0);
  assert.equal(fx.events_dropped, 0);
  assert.equal(fx.queue_dropped, 0);
  assert.equal(s.queue_full, 0);
}

function f_url(fleet) {
  if (fleet.exit) throw new Error(`argonaut fleet exited ${JSON.stringify(fleet.exit)}: ${fleet.stderr}`);
  return fleet.url;
}

/** A client that stops reading loses messages (counted); the server, the robot's events and a
 * fast client go on. Also the figure for docs/PERFORMANCE.md: messages/s to one client. */
async function slowClientRun() {
  const fleet = startFleet("slow", { port: 0, max_clients: 2, client_queue_messages: 64 });
  await until("argonaut fleet to print its endpoint", () => f_url(fleet));
  const fast = client(fleet.url, "fast");
  await fast.ready();
  for (const topic of ["/tf", "/pose", "/odom", "/path"]) fast.subscribe(topic);
  const slow = await rawWs(fleet.url, [SUB]);
  await until("the slow client's greeting", () => slow.texts.length >= 2);
  slow.ws.send(JSON.stringify({ op: "subscribe", subscriptions: [1, 2, 3, 4].map((ch) => ({ id: ch, channelId: ch })) }));
  for (let t = 0; !slow.binaries; t += 0.0001) {  // its subscription is in once a message comes
    await fleet.send([odom(-1 + t)]);
    await new Promise((r) => setTimeout(r, 5));
    assert.ok(t < 0.1, "the slow client's subscription");
  }
  slow.ws._socket.pause();  // and from here it reads nothing
  const third = await rawWs(fleet.url, [SUB]);
  assert.equal(third.httpStatus, 503, "max_clients 2");

  const events = [];
  // About 11 MB in paths: more than the paused client's socket buffers hold, so its queue fills.
  const N = 5000;
  for (let i = 0; i < N; ++i) {
    events.push(odom(i * 0.001));
    if (i % 20 === 0) events.push(pathEv(i * 0.001, 400));  // about 44 kB each
  }
  const t0 = process.hrtime.bigint();
  for (let k = 0; k < events.length; k += 1000) await fleet.send(events.slice(k, k + 1000));
  const s = await fleet.finish();
  await until("the fast client closed by the server", () => fast.closed);
  const seconds = Number(fast.lastAt - fast.firstAt) / 1e9;
  log(`sent ${events.length} events in ${(Number(process.hrtime.bigint() - t0) / 1e9).toFixed(2)} s`);
  const fx = s.fleet.foxglove;
  log("summary", JSON.stringify(fx), "queue_full", s.queue_full);
  const got = fast.msgs.length;
  log(`fast client: ${got} messages (${(got / seconds).toFixed(0)}/s, ${(fx.bytes_sent / seconds / 1e6).toFixed(1)} MB/s sent in all) in ${seconds.toFixed(2)} s`);
  assert.ok(fx.messages_dropped > 0, "the paused client's messages are dropped and counted");
  assert.equal(fx.clients_refused, 1);
  assert.equal(fx.clients, 0, "the paused client is dropped at stop");
  // The fast client's stream is in order and free of duplicates, whatever was dropped.
  for (const topic of ["/odom", "/pose"]) {
    const ts = fast.on(topic).map((m) => m.ts);
    for (let i = 1; i < ts.length; ++i) assert.ok(ts[i] > ts[i - 1], `${topic} in order, no duplicate`);
  }
  assert.ok(fast.on("/odom").length > 0 && fast.on("/path").length > 0);
  // Every event the bridge took was either written to each subscribed client or counted.
  assert.ok(fx.events_published + fx.events_dropped + fx.queue_dropped === s.events_offered,
    `events accounted: ${fx.events_published} + ${fx.events_dropped} + ${fx.queue_dropped} vs ${s.events_offered}`);
  slow.ws.terminate();
}

/** One client on every odometry channel, N odometry events as fast as argonaut takes them:
 * messages/s delivered and argonaut's CPU time (user + system) per message. */
async function bench(n) {
  const fleet = startFleet("bench", { port: 0, client_queue_messages: 65536 });
  await until("argonaut fleet to print its endpoint", () => f_url(fleet));
  const c = client(fleet.url, "bench");
  await c.ready();
  for (const topic of ["/tf", "/pose", "/odom"]) c.subscribe(topic);
  for (let t = -1; !c.on("/odom").length; t += 0.001) {
    await fleet.send([odom(t)]);
    await new Promise((r) => setTimeout(r, 5));
  }
  const cpu = () => {
    const f = fs.readFileSync(`/proc/${fleet.proc.pid}/stat`, "utf8").split(") ")[1].split(" ");
    return (Number(f[11]) + Number(f[12])) / 100;  // utime + stime, in clock ticks of 10 ms
  };
  const before = c.msgs.length, cpu0 = cpu(), t0 = process.hrtime.bigint();
  const events = Array.from({ length: n }, (_, i) => odom(i * 0.001));
  for (let k = 0; k < n; k += 1000) await fleet.send(events.slice(k, k + 1000));
  await until("every bench message", () => c.msgs.length >= before + 3 * n, 120000);
  const s = Number(process.hrtime.bigint() - t0) / 1e9, cpuS = cpu() - cpu0;
  const got = c.msgs.length - before;
  c.fc.close();
  const sum = await fleet.finish();
  log(`bench: ${got} messages (${n} odometry events x 3 channels) in ${s.toFixed(2)} s: ` +
      `${(got / s).toFixed(0)} messages/s to one client, argonaut ${cpuS.toFixed(2)} s CPU ` +
      `(${(cpuS / got * 1e6).toFixed(1)} us per message, replay parsing included), ` +
      `dropped ${sum.fleet.foxglove.messages_dropped}`);
}

(async () => {
  if (benchFlag === "--bench") {
    await bench(Number(benchN) || 20000);
    process.exit(0);
  }
  await protocolRun();
  await slowClientRun();
  log("ok");
  process.exit(0);
})().catch((e) => {
  console.error("foxglove_client_test: FAILED:", e && e.stack ? e.stack : e);
  process.exit(1);
});
