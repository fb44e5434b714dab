// An independent Foxglove client for the bridge's integration test, built on Foxglove's own
// npm packages (installed into the build tree by npm_install.sh): @foxglove/ws-protocol speaks
// the protocol, @foxglove/rosmsg parses every advertised ros2msg schema, and
// @foxglove/rosmsg2-serialization decodes the odometry payloads and encodes a Twist for
// /cmd_vel. Prints one JSON line with what it saw and exits 0 after COUNT odometry messages.
//   node foxglove_js_client.cjs URL COUNT [TIMEOUT_S]
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader, MessageWriter } = require("@foxglove/rosmsg2-serialization");
const WebSocket = require("ws");

const [url, countArg, timeoutArg] = process.argv.slice(2);
const count = Number(countArg ?? 5);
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

const report = { capabilities: null, channels: {}, schema_errors: [], odom: [], time_frames: 0,
                 last_time_ns: null, statuses: [] };
const finish = (code, error) => {
  if (error) report.error = String(error);
  process.stdout.write(JSON.stringify(report) + "\n");
  process.exit(code);
};
setTimeout(() => finish(1, "timeout"), 1000 * Number(timeoutArg ?? 30));

const client = new FoxgloveClient({
  ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
});
const readers = new Map();  // subscription id -> MessageReader
client.on("error", (e) => finish(1, e));
client.on("serverInfo", (info) => { report.capabilities = info.capabilities; });
client.on("status", (s) => { report.statuses.push(s); });
client.on("advertise", (channels) => {
  for (const ch of channels) {
    report.channels[ch.topic] = { schemaName: ch.schemaName, encoding: ch.encoding,
                                  schemaEncoding: ch.schemaEncoding };
    let reader;
    try {
      reader = new MessageReader(parse(ch.schema, { ros2: true }));
    } catch (e) {
      report.schema_errors.push(`${ch.topic}: ${e}`);
      continue;
    }
    if (ch.topic === "/trustfly/odom") {
      readers.set(client.subscribe(ch.id), reader);
    }
  }
  const cmd = client.advertise({ topic: "/cmd_vel", encoding: "cdr",
                                 schemaName: "geometry_msgs/msg/Twist",
                                 schemaEncoding: "ros2msg", schema: TWIST });
  const writer = new MessageWriter(parse(TWIST, { ros2: true }));
  client.sendMessage(cmd, writer.writeMessage({ linear: { x: 0.6, y: 0, z: 0 },
                                                angular: { x: 0, y: 0, z: -0.3 } }));
});
client.on("time", (t) => { report.time_frames += 1; report.last_time_ns = t.timestamp.toString(); });
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const reader = readers.get(subscriptionId);
  if (!reader) return;
  const m = reader.readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
  report.odom.push({ x: m.pose.pose.position.x, y: m.pose.pose.position.y,
                     w: m.pose.pose.orientation.w, frame_id: m.header.frame_id,
                     child_frame_id: m.child_frame_id, vx: m.twist.twist.linear.x,
                     covariance_length: m.pose.covariance.length,
                     timestamp_ns: timestamp.toString() });
  if (report.odom.length >= count) {
    client.close();
    finish(0);
  }
});
