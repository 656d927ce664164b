// Read an MCAP bag with Foxglove's libraries and decode every message (an independent reader check).
//
//   npm install @mcap/core @foxglove/rosmsg @foxglove/rosmsg2-serialization   (in a scratch folder)
//   NODE_PATH=<that folder>/node_modules node scripts/foxglove_read.js BAG/BAG.mcap
//
// Prints the header, the message count per topic, the summary statistics and the first
// shaft/state message as decoded; exits 1 on any read or decode error.  Uncompressed chunks only.
const fs = require("fs");
const { McapIndexedReader } = require("@mcap/core");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");
async function main() {
  const path = process.argv[2];
  const buf = fs.readFileSync(path);
  const readable = { size: async () => BigInt(buf.length), read: async (off, len) => buf.subarray(Number(off), Number(off + len)) };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers: {} });
  const readers = new Map();
  let n = 0, first = null, counts = {};
  for await (const msg of reader.readMessages()) {
    const ch = reader.channelsById.get(msg.channelId);
    const schema = reader.schemasById.get(ch.schemaId);
    if (!readers.has(ch.id)) {
      const defs = parse(new TextDecoder().decode(schema.data), { ros2: true });
      readers.set(ch.id, new MessageReader(defs));
    }
    const decoded = readers.get(ch.id).readMessage(msg.data);
    counts[ch.topic] = (counts[ch.topic] || 0) + 1;
    if (ch.topic === "/shaft/state" && first === null) first = decoded;
    n++;
  }
  console.log(JSON.stringify({ profile: reader.header.profile, library: reader.header.library, messages: n, counts,
    stats: Number(reader.statistics.messageCount), chunks: reader.chunkIndexes.length, metadata: [...reader.metadataIndexes].map(m => m.name),
    first: first && { name: first.name, velocity: Array.from(first.velocity), effort: Array.from(first.effort), stamp: first.header.stamp } }));
}
main().catch((e) => { console.error("ERROR", e); process.exit(1); });
