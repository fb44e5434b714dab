// A Foxglove client on a live mission's bridge, built on Foxglove's own npm packages
// (@foxglove/ws-protocol, @foxglove/rosmsg, @foxglove/rosmsg2-serialization, installed into the
// build tree by bridge_dds.npm_install). In order: subscribes to /trustfly/odom, /tf, /clock and
// /trustfly/trust and decodes every message with its advertised schema; holds still for STILL_S
// (publishes nothing) and records how far x drifts; on a second connection sends bad input and
// records the status replies to each; then publishes /cmd_vel forward at 10 Hz for MOVE_S and
// records how far x grows. Prints one JSON line and exits 0 (1 on an error or the time limit).
//   node live_client.cjs NPM_DIR URL [TIMEOUT_S]
"use strict";
const path = require("path");
const [npmDir, url, timeoutArg] = process.argv.slice(2);
const need = (name) => require(path.join(npmDir, "node_modules", name));
const { FoxgloveClient } = need("@foxglove/ws-protocol");
const { parse } = need("@foxglove/rosmsg");
const { MessageReader, MessageWriter } = need("@foxglove/rosmsg2-serialization");
const WebSocket = need("ws");

const TOPICS = ["/trustfly/odom", "/tf", "/clock", "/trustfly/trust"];
const MIN_COUNT = { "/trustfly/odom": 100, "/tf": 100, "/clock": 100, "/trustfly/trust": 100 };
const STILL_S = 5;
const MOVE_S = 12;
const MOVE_VX = 1.5;
const TWIST = [
  "geometry_msgs/Vector3 linear",
  "geometry_msgs/Vector3 angular",
  "=".repeat(80),
  "MSG: geometry_msgs/Vector3",
  "float64 x",
  "float64 y",
  "float64 z",
  "",
].join("\n");
const twistWriter = new MessageWriter(parse(TWIST, { ros2: true }));
const twist = (vx, wz) => twistWriter.writeMessage({ linear: { x: vx, y: 0, z: 0 },
                                                     angular: { x: 0, y: 0, z: wz } });

const report = { counts: Object.fromEntries(TOPICS.map((t) => [t, 0])), channels: {},
                 decode_errors: [], still: null, bad_inputs: [], move: null, odom: [],
                 time_frames: 0, main_statuses: [] };
const finish = (code, error) => {
  if (error) report.error = String(error && error.stack ? error.stack : error);
  process.stdout.write(JSON.stringify(report) + "\n");
  process.exit(code);
};
setTimeout(() => finish(1, "timeout"), 1000 * Number(timeoutArg ?? 90));
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const until = async (fn, ms, what) => {
  const end = Date.now() + ms;
  while (!fn()) {
    if (Date.now() > end) throw new Error(`timed out waiting for ${what}`);
    await sleep(20);
  }
};

// Main connection: subscriptions and decoding.
const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
const subs = new Map();  // subscription id -> { topic, reader }
let lastOdom = null;
client.on("error", (e) => finish(1, e));
client.on("status", (s) => report.main_statuses.push(s));
client.on("time", () => { report.time_frames += 1; });
client.on("advertise", (channels) => {
  for (const ch of channels) {
    if (!TOPICS.includes(ch.topic) || report.channels[ch.topic]) continue;
    report.channels[ch.topic] = { id: ch.id, schemaName: ch.schemaName, encoding: ch.encoding,
                                  schemaEncoding: ch.schemaEncoding };
    try {
      const reader = new MessageReader(parse(ch.schema, { ros2: true }));
      subs.set(client.subscribe(ch.id), { topic: ch.topic, reader });
    } catch (e) {
      report.decode_errors.push(`${ch.topic} schema: ${e}`);
    }
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const sub = subs.get(subscriptionId);
  if (!sub) return;
  let m;
  try {
    m = sub.reader.readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
  } catch (e) {
    if (report.decode_errors.length < 20) report.decode_errors.push(`${sub.topic}: ${e}`);
    return;
  }
  report.counts[sub.topic] += 1;
  if (sub.topic === "/trustfly/odom") {
    const st = m.header.stamp;
    lastOdom = { sec: st.sec, nanosec: st.nanosec, x: m.pose.pose.position.x };
    report.odom.push([st.sec, st.nanosec, m.pose.pose.position.x]);
  }
});

// Second connection for the bad input: every status reply it gets is kept.
function rawConnection() {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
    const conn = { ws, statuses: [], serverInfo: false };
    ws.on("message", (data, isBinary) => {
      if (isBinary) return;
      let msg;
      try { msg = JSON.parse(data.toString()); } catch { return; }
      if (msg.op === "serverInfo") conn.serverInfo = true;
      if (msg.op === "status") conn.statuses.push(msg);
    });
    ws.on("error", reject);
    ws.on("open", () => resolve(conn));
  });
}
const clientMessage = (channelId, payload) => {
  const b = Buffer.alloc(5 + payload.length);
  b.writeUInt8(0x01, 0);
  b.writeUInt32LE(channelId, 1);
  Buffer.from(payload).copy(b, 5);
  return b;
};
const nanTwist = twist(0, 0);
new DataView(nanTwist.buffer, nanTwist.byteOffset).setFloat64(4, NaN, true);  // linear.x
const BAD = [
  ["garbage binary frame", Buffer.from([0xee, 0x13, 0x37, 0x00, 0xff])],
  ["text frame that is not JSON", "this is {not json"],
  ["unknown op", JSON.stringify({ op: "teleport", where: "moon" })],
  ["subscribe to an unknown channel id",
   JSON.stringify({ op: "subscribe", subscriptions: [{ id: 77, channelId: 987654 }] })],
  ["clientAdvertise of /cmd_vel with a wrong schema name",
   JSON.stringify({ op: "advertise", channels: [{ id: 20, topic: "/cmd_vel", encoding: "json",
                                                  schemaName: "std_msgs/msg/String" }] })],
  ["json /cmd_vel Twist with linear.x 1e999", clientMessage(21,
   Buffer.from('{"linear": {"x": 1e999, "y": 0, "z": 0}, "angular": {"x": 0, "y": 0, "z": 0}}'))],
  ["cdr /cmd_vel Twist with linear.x NaN", clientMessage(22, nanTwist)],
];

async function sendBadInput() {
  const conn = await rawConnection();
  await until(() => conn.serverInfo, 5000, "serverInfo on the second connection");
  // Valid advertisements the non-finite payloads are sent on.
  conn.ws.send(JSON.stringify({ op: "advertise", channels: [
    { id: 21, topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/msg/Twist" },
    { id: 22, topic: "/cmd_vel", encoding: "cdr", schemaName: "geometry_msgs/msg/Twist",
      schemaEncoding: "ros2msg", schema: TWIST }] }));
  await sleep(300);
  report.statuses_after_valid_advertise = conn.statuses.splice(0);
  for (const [what, frame] of BAD) {
    const before = conn.statuses.length;
    conn.ws.send(frame);
    try {
      await until(() => conn.statuses.length > before, 3000, `a status for ${what}`);
    } catch { /* recorded as no reply */ }
    await sleep(150);
    report.bad_inputs.push({ what, statuses: conn.statuses.slice(before) });
  }
  conn.ws.send(JSON.stringify({ op: "unadvertise", channelIds: [21, 22] }));
  await sleep(200);
  conn.ws.close();
}

async function main() {
  await until(() => lastOdom, 60000, "the first odometry message");
  // Still: nothing published for STILL_S.
  const x0 = lastOdom.x;
  let drift = 0;
  const stillEnd = Date.now() + STILL_S * 1000;
  while (Date.now() < stillEnd) {
    drift = Math.max(drift, Math.abs(lastOdom.x - x0));
    await sleep(10);
  }
  report.still = { seconds: STILL_S, x0, x_end: lastOdom.x, max_drift_m: drift };

  await sendBadInput();

  // Move: forward MOVE_VX at 10 Hz for MOVE_S.
  const cmd = client.advertise({ topic: "/cmd_vel", encoding: "cdr",
                                 schemaName: "geometry_msgs/msg/Twist",
                                 schemaEncoding: "ros2msg", schema: TWIST });
  const xs = lastOdom.x;
  let published = 0;
  const moveEnd = Date.now() + MOVE_S * 1000;
  while (Date.now() < moveEnd) {
    client.sendMessage(cmd, twist(MOVE_VX, 0));
    published += 1;
    await sleep(100);
  }
  client.unadvertise(cmd);
  report.move = { seconds: MOVE_S, vx_mps: MOVE_VX, published, x_start: xs, x_end: lastOdom.x,
                  moved_m: lastOdom.x - xs };

  await until(() => TOPICS.every((t) => report.counts[t] >= MIN_COUNT[t]), 20000,
              "the minimum message counts");
  client.close();
  finish(0);
}

client.on("open", () => { main().catch((e) => finish(1, e)); });
