// Decoding the bridge's channels: each carries CDR (with its 4-byte encapsulation header) and
// a ros2msg schema, which @foxglove/rosmsg parses and @foxglove/rosmsg2-serialization reads.
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const readers = new Map();  // schemaName + schema -> MessageReader

// The reader for an advertised channel (cached per schema), or null when the schema does not
// parse (then the channel is left alone).
export function readerFor(channel) {
  const key = `${channel.schemaName}\n${channel.schema}`;
  if (!readers.has(key)) {
    let reader = null;
    try {
      reader = new MessageReader(parse(channel.schema, { ros2: true }));
    } catch (e) {
      console.warn(`schema of ${channel.topic} does not parse: ${e}`);
    }
    readers.set(key, reader);
  }
  return readers.get(key);
}

// Yaw [rad] of a unit quaternion {x, y, z, w} (rotation about +z of the map frame).
export function yawOf(q) {
  return Math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
}
