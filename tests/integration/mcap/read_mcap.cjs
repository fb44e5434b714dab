// An independent reader for trustfly's MCAP files, built on Foxglove's own npm packages
// (installed into the build tree by npm_install.sh): @mcap/core's McapIndexedReader reads the
// footer, summary, chunk indexes and message indexes and every message through them (CRCs
// validated), its McapStreamReader reads the file front to back, @foxglove/wasm-zstd and
// @foxglove/wasm-lz4 decompress the chunks, @foxglove/rosmsg parses the ros2msg schemas and
// @foxglove/rosmsg2-serialization decodes the CDR payloads. Prints one JSON line.
//   node read_mcap.cjs FILE.mcap
"use strict";
const fs = require("fs");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const zstd = require("@foxglove/wasm-zstd");
const lz4 = require("@foxglove/wasm-lz4");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

const hex = (u8) => Buffer.from(u8.buffer, u8.byteOffset, u8.byteLength).toString("hex");
const str = (v) => (typeof v === "bigint" ? v.toString() : v);

async function main() {
  const [file] = process.argv.slice(2);
  await zstd.isLoaded;
  await lz4.isLoaded;
  const decompressHandlers = {
    zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
    lz4: (buffer, size) => lz4(buffer, Number(size)),
  };
  const bytes = fs.readFileSync(file);
  const readable = {
    size: async () => BigInt(bytes.byteLength),
    read: async (offset, size) => {
      if (offset + size > BigInt(bytes.byteLength)) throw new Error("read past the end");
      return new Uint8Array(bytes.buffer, bytes.byteOffset + Number(offset), Number(size));
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const report = {
    header: reader.header,
    footer: { summaryStart: str(reader.footer.summaryStart),
              summaryOffsetStart: str(reader.footer.summaryOffsetStart),
              summaryCrc: reader.footer.summaryCrc },
    summaryOffsetOpcodes: [...reader.summaryOffsetsByOpcode.keys()].sort((a, b) => a - b),
    dataSectionCrc: reader.dataSectionCrc ?? 0,
    schemas: [], channels: [], chunkIndexes: [], messages: [], decoded: {}, decode_errors: [],
  };
  const s = reader.statistics;
  report.statistics = s && {
    messageCount: str(s.messageCount), schemaCount: s.schemaCount, channelCount: s.channelCount,
    attachmentCount: s.attachmentCount, metadataCount: s.metadataCount, chunkCount: s.chunkCount,
    messageStartTime: str(s.messageStartTime), messageEndTime: str(s.messageEndTime),
    channelMessageCounts: Object.fromEntries(
      [...s.channelMessageCounts].map(([id, n]) => [id, str(n)])),
  };
  const decoders = new Map();  // schema id -> MessageReader
  for (const schema of reader.schemasById.values()) {
    report.schemas.push({ id: schema.id, name: schema.name, encoding: schema.encoding });
    try {
      const text = new TextDecoder().decode(schema.data);
      decoders.set(schema.id, new MessageReader(parse(text, { ros2: true })));
    } catch (e) {
      report.decode_errors.push(`${schema.name}: ${e}`);
    }
  }
  for (const c of reader.channelsById.values()) {
    report.channels.push({ id: c.id, schemaId: c.schemaId, topic: c.topic,
                           messageEncoding: c.messageEncoding,
                           metadata: Object.fromEntries(c.metadata) });
  }
  for (const ci of reader.chunkIndexes) {
    report.chunkIndexes.push({ compression: ci.compression,
                               compressedSize: str(ci.compressedSize),
                               uncompressedSize: str(ci.uncompressedSize),
                               messageIndexChannels: [...ci.messageIndexOffsets.keys()] });
  }
  // Every message through the indexes, in log-time order.
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    report.messages.push({ channelId: m.channelId, sequence: m.sequence,
                           logTime: str(m.logTime), publishTime: str(m.publishTime),
                           data: hex(m.data) });
    const channel = reader.channelsById.get(m.channelId);
    const decoder = decoders.get(channel.schemaId);
    if (decoder && !(channel.topic in report.decoded)) {
      try {
        report.decoded[channel.topic] = decoder.readMessage(m.data);
      } catch (e) {
        report.decode_errors.push(`${channel.topic}: ${e}`);
      }
    }
  }
  // One topic through its message indexes alone, and the whole file in reverse.
  report.topicCounts = {};
  for (const c of reader.channelsById.values()) {
    let n = 0;
    for await (const _ of reader.readMessages({ topics: [c.topic] })) n++;
    report.topicCounts[c.topic] = n;
  }
  report.reverseCount = 0;
  let previous;
  report.reverseOrdered = true;
  for await (const m of reader.readMessages({ reverse: true })) {
    if (previous !== undefined && m.logTime > previous) report.reverseOrdered = false;
    previous = m.logTime;
    report.reverseCount++;
  }
  // Front to back with the stream reader (chunk CRCs validated, duplicate records compared).
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  const streamCounts = {};
  for (let r; (r = stream.nextRecord()); ) streamCounts[r.type] = (streamCounts[r.type] ?? 0) + 1;
  report.streamDone = stream.done();
  report.streamCounts = streamCounts;
  process.stdout.write(JSON.stringify(report) + "\n");
}

main().catch((e) => {
  process.stdout.write(JSON.stringify({ error: String(e && e.stack ? e.stack : e) }) + "\n");
  process.exit(1);
});
