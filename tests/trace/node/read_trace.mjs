// Reads an MCAP file with the TypeScript MCAP implementation (@mcap/core, zstd via fzstd) and prints
// one JSON document: header, metadata, schemas, channels, attachments and every message, read both
// through the index (McapIndexedReader) and by streaming (McapStreamReader).
// Used by tests/test_mcap_typescript.py; it judges nothing, the Python test compares.
import { readFile, open } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { decompress } from "fzstd";

const decompressHandlers = {
  zstd: (buffer, decompressedSize) => {
    const out = decompress(buffer);
    if (BigInt(out.byteLength) !== decompressedSize) {
      throw new Error(`zstd chunk: ${out.byteLength} bytes, header says ${decompressedSize}`);
    }
    return out;
  },
};

const b64 = (bytes) => Buffer.from(bytes.buffer, bytes.byteOffset, bytes.byteLength).toString("base64");

function message(record, channels) {
  return {
    topic: channels.get(record.channelId).topic,
    sequence: record.sequence,
    logTime: record.logTime.toString(),
    publishTime: record.publishTime.toString(),
    data: b64(record.data),
  };
}

async function indexed(path) {
  const handle = await open(path, "r");
  try {
    const size = BigInt((await handle.stat()).size);
    const readable = {
      size: async () => size,
      read: async (offset, length) => {
        const buffer = new Uint8Array(Number(length));
        await handle.read(buffer, 0, Number(length), Number(offset));
        return buffer;
      },
    };
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    const messages = [];
    for await (const record of reader.readMessages({ validateCrcs: true })) {
      messages.push(message(record, reader.channelsById));
    }
    const metadata = [];
    for await (const record of reader.readMetadata()) {
      metadata.push({ name: record.name, values: Object.fromEntries(record.metadata) });
    }
    const attachments = [];
    for await (const record of reader.readAttachments({ validateCrcs: true })) {
      attachments.push({ name: record.name, mediaType: record.mediaType, logTime: record.logTime.toString(),
        data: b64(record.data) });
    }
    const channels = [...reader.channelsById.values()].map((c) => ({
      topic: c.topic, messageEncoding: c.messageEncoding,
      schema: reader.schemasById.get(c.schemaId)?.name ?? null,
      schemaEncoding: reader.schemasById.get(c.schemaId)?.encoding ?? null,
    }));
    return {
      header: { profile: reader.header.profile, library: reader.header.library },
      messageCount: reader.statistics ? Number(reader.statistics.messageCount) : null,
      messages, metadata, attachments, channels,
    };
  } finally {
    await handle.close();
  }
}

async function streamed(path) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(await readFile(path));
  const channels = new Map();
  const messages = [];
  const order = [];
  let error = null;
  try {
    for (let record; (record = reader.nextRecord()); ) {
      order.push(record.type);
      if (record.type === "Channel") channels.set(record.id, record);
      if (record.type === "Message") messages.push(message(record, channels));
    }
  } catch (e) {
    error = String(e.message ?? e); // a cut file ends in an error after its last complete record
  }
  return { messages, firstRecords: order.slice(0, 3), done: reader.done(), error };
}

const path = process.argv[2];
const mode = process.argv[3] ?? "both";
const out = {};
if (mode !== "stream") out.indexed = await indexed(path);
out.streamed = await streamed(path);
process.stdout.write(JSON.stringify(out));
