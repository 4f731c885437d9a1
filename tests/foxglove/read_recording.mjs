#!/usr/bin/env node
// Reads an asimov MCAP recording the way Foxglove does, and prints what it found as one JSON object.
//
//   node tests/foxglove/read_recording.mjs FILE.mcap
//
// Two passes, with the libraries Foxglove itself uses:
//   indexed: McapIndexedReader (how Foxglove opens a local file: it needs the footer, the
//            summary and the chunk indexes), messages in log-time order, metadata through
//            the metadata index;
//   stream:  McapStreamReader fed the file in 64 KiB pieces (how Foxglove reads a stream),
//            records in file order, up to the end or the first error.
// Chunks are decompressed with @foxglove/wasm-zstd, as @mcap/support's loadDecompressHandlers
// does. Each message is decoded with protobufjs from its schema's FileDescriptorSet, as
// Foxglove's parseProtobufSchema does (FileDescriptorSet.decode, Root.fromDescriptor,
// resolveAll, lookupType(schema.name)), field names kept as in the .proto, then turned into
// a plain object with toObject({defaults: true, longs: String, enums: String}).
//
// The camera's foxglove.CompressedImage and the microphone's foxglove.RawAudio decode the same
// way (their `data` comes out as base64); each also gets a `media` summary read from the
// bytes themselves: the JPEG's size from its SOF marker, the audio's samples per channel.
//
// Exit status: 0 both passes read the file and every message decoded; 3 the indexed reader
// refused the file (its error on stderr; the JSON, with the stream pass, is still printed);
// 4 a schema could not be parsed or a message could not be decoded; 1 anything else.

import { open } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import * as zstd from "@foxglove/wasm-zstd";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor.js";

const STREAM_PIECE = 64 * 1024;

function usage() {
  process.stderr.write("usage: node read_recording.mjs FILE.mcap\n");
  process.exit(1);
}

/** An IReadable over a file handle, as @mcap/nodejs's FileHandleReadable. */
function fileReadable(handle, size) {
  return {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const buffer = new Uint8Array(Number(length));
      let done = 0;
      while (done < buffer.length) {
        const { bytesRead } = await handle.read(
          buffer,
          done,
          buffer.length - done,
          Number(offset) + done,
        );
        if (bytesRead === 0) throw new Error(`short read at offset ${Number(offset) + done}`);
        done += bytesRead;
      }
      return buffer;
    },
  };
}

/** Decoders per schema id, built once, as Foxglove does for protobuf channels. */
class Decoders {
  #bySchema = new Map();
  errors = [];

  decoder(schema) {
    let entry = this.#bySchema.get(schema.id);
    if (entry === undefined) {
      entry = this.#build(schema);
      this.#bySchema.set(schema.id, entry);
    }
    return entry;
  }

  #build(schema) {
    try {
      if (schema.encoding !== "protobuf") throw new Error(`schema encoding ${schema.encoding}`);
      const set = descriptor.FileDescriptorSet.decode(schema.data);
      // keepCase: field names as in the .proto (snake_case), as Foxglove shows them
      // (protobufjs 7, which Foxglove bundles, keeps them; 8 camelCases unless told).
      const root = protobuf.Root.fromDescriptor(set, { keepCase: true });
      root.resolveAll();
      const type = root.lookupType(schema.name);
      return { type, error: null };
    } catch (error) {
      const text = `schema ${schema.id} ${JSON.stringify(schema.name)}: ${error.message}`;
      this.errors.push(text);
      return { type: null, error: text };
    }
  }

  decode(schema, data) {
    const { type, error } = this.decoder(schema);
    if (type === null) return { decoded: null, error };
    try {
      const message = type.decode(data);
      const object = type.toObject(message, {
        defaults: true,
        longs: String,
        enums: String,
        bytes: String,
      });
      return { decoded: object, error: null };
    } catch (err) {
      const text = `decoding a ${schema.name}: ${err.message}`;
      this.errors.push(text);
      return { decoded: null, error: text };
    }
  }
}

/** Width and height from a JPEG's start-of-frame marker (as an image decoder reads them). */
function jpegSize(bytes) {
  if (bytes.length < 4 || bytes[0] !== 0xff || bytes[1] !== 0xd8) return null;
  let at = 2;
  while (at + 9 < bytes.length) {
    if (bytes[at] !== 0xff) return null;
    const marker = bytes[at + 1];
    const length = (bytes[at + 2] << 8) | bytes[at + 3];
    // SOF0..SOF15, except DHT (C4), JPG (C8) and DAC (CC).
    if (marker >= 0xc0 && marker <= 0xcf && ![0xc4, 0xc8, 0xcc].includes(marker)) {
      return {
        height: (bytes[at + 5] << 8) | bytes[at + 6],
        width: (bytes[at + 7] << 8) | bytes[at + 8],
      };
    }
    at += 2 + length;
  }
  return null;
}

/** What a camera or microphone message holds, read from its decoded fields. */
function mediaSummary(schemaName, message) {
  if (schemaName === "foxglove.CompressedImage") {
    const data = Buffer.from(message.data, "base64");
    const size = jpegSize(data);
    return { format: message.format, frameId: message.frame_id, bytes: data.length, ...size };
  }
  if (schemaName === "foxglove.RawAudio") {
    const data = Buffer.from(message.data, "base64");
    const channels = message.number_of_channels;
    return {
      format: message.format,
      sampleRate: message.sample_rate,
      channels,
      samplesPerChannel: channels > 0 ? data.length / 2 / channels : null,
    };
  }
  return undefined;
}

function describeChannel(channel, schemas) {
  const schema = schemas.get(channel.schemaId);
  return {
    id: channel.id,
    topic: channel.topic,
    messageEncoding: channel.messageEncoding,
    schemaId: channel.schemaId,
    schemaName: schema?.name ?? null,
    schemaEncoding: schema?.encoding ?? null,
    schemaBytes: schema?.data.byteLength ?? null,
    metadata: Object.fromEntries(channel.metadata),
  };
}

function describeMessage(record, channels, schemas, decoders) {
  const channel = channels.get(record.channelId);
  const schema = channel === undefined ? undefined : schemas.get(channel.schemaId);
  const out = {
    topic: channel?.topic ?? null,
    channelId: record.channelId,
    sequence: record.sequence,
    logTime: record.logTime.toString(),
    publishTime: record.publishTime.toString(),
    message: null,
  };
  if (schema === undefined) {
    out.error = `no schema for channel ${record.channelId}`;
    decoders.errors.push(out.error);
  } else {
    const { decoded, error } = decoders.decode(schema, record.data);
    out.message = decoded;
    if (error !== null) out.error = error;
    const media = decoded === null ? undefined : mediaSummary(schema.name, decoded);
    if (media !== undefined) out.media = media;
  }
  return out;
}

function countByTopic(messages) {
  const counts = {};
  for (const { topic } of messages) counts[topic] = (counts[topic] ?? 0) + 1;
  return counts;
}

async function readIndexed(handle, size, decompressHandlers, decoders) {
  let reader;
  try {
    reader = await McapIndexedReader.Initialize({
      readable: fileReadable(handle, size),
      decompressHandlers,
    });
  } catch (error) {
    return { ok: false, error: error.message };
  }
  const schemas = reader.schemasById;
  const channels = reader.channelsById;
  const messages = [];
  const metadata = [];
  try {
    for await (const record of reader.readMessages({ validateCrcs: true })) {
      messages.push(describeMessage(record, channels, schemas, decoders));
    }
    for await (const record of reader.readMetadata()) {
      metadata.push({ name: record.name, metadata: Object.fromEntries(record.metadata) });
    }
  } catch (error) {
    return { ok: false, error: `reading: ${error.message}`, messagesRead: messages.length };
  }
  const stats = reader.statistics;
  return {
    ok: true,
    header: { profile: reader.header.profile, library: reader.header.library },
    channels: [...channels.values()].map((c) => describeChannel(c, schemas)),
    statistics:
      stats === undefined
        ? null
        : {
            messageCount: stats.messageCount.toString(),
            schemaCount: stats.schemaCount,
            channelCount: stats.channelCount,
            metadataCount: stats.metadataCount,
            chunkCount: stats.chunkCount,
            messageStartTime: stats.messageStartTime.toString(),
            messageEndTime: stats.messageEndTime.toString(),
            channelMessageCounts: Object.fromEntries(
              [...stats.channelMessageCounts].map(([id, n]) => [
                channels.get(id)?.topic ?? String(id),
                n.toString(),
              ]),
            ),
          },
    chunkIndexes: reader.chunkIndexes.map((c) => ({
      compression: c.compression,
      messageStartTime: c.messageStartTime.toString(),
      messageEndTime: c.messageEndTime.toString(),
    })),
    metadataIndexes: reader.metadataIndexes.map((m) => m.name),
    counts: countByTopic(messages),
    metadata,
    messages,
  };
}

async function readStream(handle, size, decompressHandlers, decoders) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  const schemas = new Map();
  const channels = new Map();
  const messages = [];
  const metadata = [];
  const recordTypes = {};
  let header = null;
  let error = null;
  let fed = 0;
  const piece = new Uint8Array(STREAM_PIECE);
  try {
    while (fed < size) {
      const { bytesRead } = await handle.read(piece, 0, piece.length, fed);
      if (bytesRead === 0) break;
      fed += bytesRead;
      reader.append(piece.slice(0, bytesRead));
      for (let record; (record = reader.nextRecord()); ) {
        recordTypes[record.type] = (recordTypes[record.type] ?? 0) + 1;
        switch (record.type) {
          case "Header":
            header = { profile: record.profile, library: record.library };
            break;
          case "Schema":
            schemas.set(record.id, record);
            break;
          case "Channel":
            channels.set(record.id, record);
            break;
          case "Message":
            messages.push(describeMessage(record, channels, schemas, decoders));
            break;
          case "Metadata":
            metadata.push({ name: record.name, metadata: Object.fromEntries(record.metadata) });
            break;
          default:
            break;
        }
      }
    }
  } catch (err) {
    error = err.message;
  }
  return {
    complete: reader.done(),
    error,
    bytesFed: fed,
    bytesRemaining: reader.bytesRemaining(),
    recordTypes,
    header,
    channels: [...channels.values()].map((c) => describeChannel(c, schemas)),
    counts: countByTopic(messages),
    metadata,
    messages,
  };
}

async function main() {
  const [path] = process.argv.slice(2);
  if (path === undefined || process.argv.length > 3) usage();
  await zstd.isLoaded;
  const decompressHandlers = {
    zstd: (buffer, decompressedSize) => zstd.decompress(buffer, Number(decompressedSize)),
  };
  const handle = await open(path, "r");
  let result;
  const decoders = new Decoders();
  try {
    const { size } = await handle.stat();
    const indexed = await readIndexed(handle, size, decompressHandlers, decoders);
    const stream = await readStream(handle, size, decompressHandlers, decoders);
    result = { file: path, size, indexed, stream, decodeErrors: [...new Set(decoders.errors)] };
  } finally {
    await handle.close();
  }
  process.stdout.write(`${JSON.stringify(result)}\n`);
  if (!result.indexed.ok) {
    process.stderr.write(`McapIndexedReader refused ${path}: ${result.indexed.error}\n`);
    process.exitCode = 3;
  } else if (result.decodeErrors.length > 0) {
    process.stderr.write(`protobufjs could not decode ${path}: ${result.decodeErrors[0]}\n`);
    process.exitCode = 4;
  }
}

main().catch((error) => {
  process.stderr.write(`read_recording.mjs: ${error.stack ?? error}\n`);
  process.exit(1);
});
