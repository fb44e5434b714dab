// Reads a mission's recording (mission.mcap) with Foxglove's own npm packages, independently
// of trustfly's code: @mcap/core's indexed reader (footer, summary, chunk and message indexes,
// CRCs validated), @foxglove/rosmsg + @foxglove/rosmsg2-serialization to decode every message
// with the schema embedded in the file. Prints one JSON line: header, statistics, channels,
// per-topic counts and decode failures, /clock and odometry samples, trust values.
//   node read_mission_mcap.cjs NPM_DIR FILE.mcap
"use strict";
const path = require("path");
const [npmDir, file] = process.argv.slice(2);
const need = (name) => require(path.join(npmDir, "node_modules", name));
const fs = require("fs");
const { McapIndexedReader } = need("@mcap/core");
const zstd = need("@foxglove/wasm-zstd");
const lz4 = need("@foxglove/wasm-lz4");
const { parse } = need("@foxglove/rosmsg");
const { MessageReader } = need("@foxglove/rosmsg2-serialization");

const str = (v) => (typeof v === "bigint" ? v.toString() : v);
const ns = (t) => BigInt(t.sec) * 1000000000n + BigInt(t.nanosec);

async function main() {
  await zstd.isLoaded;
  await lz4.isLoaded;
  const bytes = fs.readFileSync(file);
  const reader = await McapIndexedReader.Initialize({
    readable: {
      size: async () => BigInt(bytes.byteLength),
      read: async (offset, size) =>
        new Uint8Array(bytes.buffer, bytes.byteOffset + Number(offset), Number(size)),
    },
    decompressHandlers: {
      zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
      lz4: (buffer, size) => lz4(buffer, Number(size)),
    },
  });
  const s = reader.statistics;
  const out = {
    header: reader.header,
    statistics: { messageCount: str(s.messageCount), channelCount: s.channelCount,
                  schemaCount: s.schemaCount, chunkCount: s.chunkCount,
                  messageStartTime: str(s.messageStartTime),
                  messageEndTime: str(s.messageEndTime) },
    chunkIndexes: reader.chunkIndexes.length,
    channels: [], counts: {}, decodeErrors: {}, ordered: true,
    clock: [], odom: [], trust: [],
  };
  const decoders = new Map();
  for (const c of reader.channelsById.values()) {
    const schema = reader.schemasById.get(c.schemaId);
    out.channels.push({ topic: c.topic, schema: schema.name, schemaEncoding: schema.encoding,
                        messageEncoding: c.messageEncoding,
                        hasQos: c.metadata.has("offered_qos_profiles") });
    decoders.set(c.id, new MessageReader(parse(new TextDecoder().decode(schema.data),
                                                { ros2: true })));
    out.counts[c.topic] = 0;
    out.decodeErrors[c.topic] = 0;
  }
  let last = -1n;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const topic = reader.channelsById.get(m.channelId).topic;
    if (m.logTime < last) out.ordered = false;
    last = m.logTime;
    out.counts[topic]++;
    let msg;
    try {
      msg = decoders.get(m.channelId).readMessage(m.data);
    } catch (e) {
      out.decodeErrors[topic]++;
      continue;
    }
    if (topic === "/clock") out.clock.push([str(ns(msg.clock)), str(m.logTime)]);
    if (topic === "/trustfly/odom") {
      const p = msg.pose.pose.position;
      out.odom.push([str(ns(msg.header.stamp)), p.x, p.y, p.z, msg.child_frame_id]);
    }
    if (topic === "/trustfly/trust") out.trust.push([str(m.logTime), msg.data]);
  }
  process.stdout.write(JSON.stringify(out) + "\n");
}

main().catch((e) => {
  process.stdout.write(JSON.stringify({ error: String(e && e.stack ? e.stack : e) }) + "\n");
  process.exit(1);
});
