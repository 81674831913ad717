// Reads an MCAP file with the official TypeScript readers (@mcap/core,
// @mcap/support: zstd/lz4, protobuf descriptors through protobufjs) twice:
// as a stream, record by record with every CRC checked (the checks `mcap
// doctor` makes of the records), and through its summary and indexes. Every
// message is decoded against its channel's schema (protobuf: the schema's
// FileDescriptorSet; JSON: parsed). Writes what it found as JSON for
// tests/unit/tools/check_export.py to judge.
//
//   node mcap_check.mjs FILE.mcap OUT.json
import { createRequire } from 'node:module';
import { readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const vendor = process.env.CONTACTD_VIEW_VENDOR || path.join(here, '..', '..', '..', 'build', 'view', 'node_modules');
const require = createRequire(path.join(vendor, 'noop.js'));
const { McapStreamReader, McapIndexedReader } = require('@mcap/core');
const { loadDecompressHandlers, protobufFromBinaryDescriptor } = require('@mcap/support');

const [file, out] = process.argv.slice(2);
const data = new Uint8Array(readFileSync(file));
const decompressHandlers = await loadDecompressHandlers();
const res = { errors: [], records: {}, schemas: [], channels: [], topics: {}, stream_messages: 0,
              indexed_messages: 0, undecodable: [], sequence_problems: [], log_time_disorder: 0, samples: {} };

// ---- the stream, every CRC
const schemas = new Map(), channels = new Map(), decoders = new Map();
const lastSeq = new Map();
try {
  const r = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  r.append(data);
  let rec, prevLog = -1n;
  while ((rec = r.nextRecord())) {
    res.records[rec.type] = (res.records[rec.type] || 0) + 1;
    if (rec.type === 'Schema') {
      schemas.set(rec.id, rec);
      res.schemas.push({ id: rec.id, name: rec.name, encoding: rec.encoding, bytes: rec.data.length });
    } else if (rec.type === 'Channel') {
      channels.set(rec.id, rec);
      res.channels.push({ id: rec.id, topic: rec.topic, schemaId: rec.schemaId, messageEncoding: rec.messageEncoding });
    } else if (rec.type === 'Message') {
      res.stream_messages++;
      const ch = channels.get(rec.channelId);
      const t = res.topics[ch.topic] || (res.topics[ch.topic] = { count: 0, first_log: null, last_log: null });
      t.count++;
      if (t.first_log === null) t.first_log = String(rec.logTime);
      t.last_log = String(rec.logTime);
      if (rec.logTime < prevLog) res.log_time_disorder++;
      prevLog = rec.logTime;
      const prev = lastSeq.get(rec.channelId) ?? 0;
      if (rec.sequence !== prev + 1 && res.sequence_problems.length < 5) {
        res.sequence_problems.push(`${ch.topic}: sequence ${rec.sequence} after ${prev}`);
      }
      lastSeq.set(rec.channelId, rec.sequence);
      try {
        let msg;
        if (ch.messageEncoding === 'json') {
          msg = JSON.parse(new TextDecoder().decode(rec.data));
        } else if (ch.messageEncoding === 'protobuf') {
          let dec = decoders.get(ch.schemaId);
          if (!dec) {
            const s = schemas.get(ch.schemaId);
            dec = protobufFromBinaryDescriptor(s.data).lookupType(s.name);
            decoders.set(ch.schemaId, dec);
          }
          msg = dec.toObject(dec.decode(rec.data), { longs: String, defaults: true });
        } else {
          throw new Error('unknown encoding ' + ch.messageEncoding);
        }
        // a few decoded messages per topic, for the test to compare
        const k = (res.samples[ch.topic] ||= []);
        if (k.length < 3 || t.count % 500 === 0) {
          if (k.length < 12) k.push({ logTime: String(rec.logTime), publishTime: String(rec.publishTime),
                                      sequence: rec.sequence, message: ch.topic === '/robot_description' ?
                                      { data_bytes: msg.data.length } : msg });
        }
      } catch (e) {
        if (res.undecodable.length < 5) res.undecodable.push(`${ch.topic}: ${e.message || e}`);
        else res.undecodable.push('...');
      }
    }
  }
  if (!r.done()) res.errors.push(`stream: ${r.bytesRemaining()} bytes left after the last record`);
} catch (e) {
  res.errors.push('stream: ' + (e.message || String(e)));
}

// ---- the summary and the indexes
try {
  const readable = { size: async () => BigInt(data.length),
                     read: async (off, size) => data.subarray(Number(off), Number(off + size)) };
  const ir = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  res.statistics = ir.statistics ? { messageCount: String(ir.statistics.messageCount),
                                     schemaCount: ir.statistics.schemaCount,
                                     channelCount: ir.statistics.channelCount,
                                     startTime: String(ir.statistics.messageStartTime),
                                     endTime: String(ir.statistics.messageEndTime) } : null;
  res.attachments = ir.attachmentIndexes.map(a => ({ name: a.name, mediaType: a.mediaType }));
  res.metadata = ir.metadataIndexes.map(m => m.name);
  for await (const m of ir.readMessages({ validateCrcs: true })) res.indexed_messages++;
} catch (e) {
  res.errors.push('indexed: ' + (e.message || String(e)));
}
writeFileSync(out, JSON.stringify(res, null, 1));
