#!/usr/bin/python3
"""An MCAP reader written from the specification (https://mcap.dev/spec),
independent of armada's: it starts at the footer, reads the summary
section, seeks to every chunk through the chunk indexes, checks the CRCs,
and reaches every message through its chunk's message index. Prints, per
topic, the message count, byte total and a CRC-32 of the payloads in log
time order, as JSON; and for the channels of Foxglove's well-known image
type, what their frames are: JPEG structure checked, sizes from the frame
headers, a CRC-32 of the decoded image bytes. Exit 1 with a message on
anything that is not MCAP."""
import base64
import json
import struct
import sys
import zlib

import zstandard

MAGIC = b"\x89MCAP0\r\n"


class Reader:
    def __init__(self, data, at=0, end=None):
        self.data, self.at, self.end = data, at, len(data) if end is None else end

    def take(self, n):
        if self.at + n > self.end:
            raise ValueError(f"record runs past its end at {self.at}")
        out = self.data[self.at:self.at + n]
        self.at += n
        return out

    def u8(self): return self.take(1)[0]
    def u16(self): return struct.unpack("<H", self.take(2))[0]
    def u32(self): return struct.unpack("<I", self.take(4))[0]
    def u64(self): return struct.unpack("<Q", self.take(8))[0]
    def string(self): return self.take(self.u32()).decode("utf-8")
    def bytes32(self): return self.take(self.u32())

    def pairs(self, key, value):
        inner = Reader(self.data, self.at, self.at + 4 + struct.unpack("<I", self.data[self.at:self.at + 4])[0])
        inner.at += 4
        out = []
        while inner.at < inner.end:
            out.append((key(inner), value(inner)))
        self.at = inner.end
        return out


def records(data, start, end):
    at = start
    while at < end:
        opcode = data[at]
        length = struct.unpack("<Q", data[at + 1:at + 9])[0]
        yield at, opcode, Reader(data, at + 9, at + 9 + length)
        at += 9 + length


def jpeg_size(data):
    """(width, height) from a baseline or progressive JPEG's frame header; None if not a whole JPEG."""
    if data[:2] != b"\xff\xd8" or data[-2:] != b"\xff\xd9":
        return None
    at = 2
    while at + 4 <= len(data):
        if data[at] != 0xFF:
            return None
        marker = data[at + 1]
        length = struct.unpack(">H", data[at + 2:at + 4])[0]
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            height, width = struct.unpack(">HH", data[at + 5:at + 9])
            return width, height
        if marker == 0xDA:
            return None  # scan data before any frame header
        at += 2 + length
    return None


def image_digest(channel, payloads):
    """What a viewer would show of a foxglove.CompressedImage channel of json messages."""
    out = {"count": 0, "jpeg": 0, "sizes": set(), "formats": set(), "frame_ids": set(), "crc": 0,
           "first_stamp_ns": None, "last_stamp_ns": None, "schema_title": channel["schema_title"]}
    for payload in payloads:
        message = json.loads(payload)
        image = base64.b64decode(message["data"], validate=True)
        stamp = message["timestamp"]["sec"] * 1_000_000_000 + message["timestamp"]["nsec"]
        out["count"] += 1
        out["crc"] = zlib.crc32(image, out["crc"])
        out["formats"].add(message["format"])
        out["frame_ids"].add(message["frame_id"])
        out["first_stamp_ns"] = stamp if out["first_stamp_ns"] is None else out["first_stamp_ns"]
        out["last_stamp_ns"] = stamp
        size = jpeg_size(image)
        if size:
            out["jpeg"] += 1
            out["sizes"].add(f"{size[0]}x{size[1]}")
    for key in ("sizes", "formats", "frame_ids"):
        out[key] = sorted(out[key])
    return out


def fail(message):
    print(message, file=sys.stderr)
    sys.exit(1)


def main(path):
    data = open(path, "rb").read()
    if data[:8] != MAGIC or data[-8:] != MAGIC:
        fail(f"{path}: no MCAP magic at both ends")
    footer = Reader(data, len(data) - 8 - 20)
    summary_start, summary_offset_start, summary_crc = footer.u64(), footer.u64(), footer.u32()
    if data[len(data) - 8 - 29] != 0x02:
        fail(f"{path}: no footer record")
    if summary_crc and zlib.crc32(data[summary_start:len(data) - 8 - 4]) != summary_crc:
        fail(f"{path}: summary CRC mismatch")

    schemas, channels, chunk_indexes, statistics, groups = {}, {}, [], None, []
    for at, opcode, r in records(data, summary_start, len(data) - 8 - 29):
        if opcode == 0x03:
            sid, name, encoding = r.u16(), r.string(), r.string()
            schemas[sid] = {"name": name, "encoding": encoding, "data": r.bytes32()}
        elif opcode == 0x04:
            cid, sid, topic, encoding = r.u16(), r.u16(), r.string(), r.string()
            channels[cid] = {"schema": sid, "topic": topic, "encoding": encoding}
        elif opcode == 0x08:
            start, end, offset, length = r.u64(), r.u64(), r.u64(), r.u64()
            index_offsets = dict(r.pairs(lambda x: x.u16(), lambda x: x.u64()))
            chunk_indexes.append({"offset": offset, "length": length, "indexes": index_offsets})
        elif opcode == 0x0B:
            count = r.u64()
            statistics = {"message_count": count}
        elif opcode == 0x0E:
            groups.append((r.u8(), r.u64(), r.u64()))
    for channel in channels.values():
        schema = schemas.get(channel["schema"])
        channel["schema_name"] = schema["name"] if schema else ""
        channel["schema_title"] = (json.loads(schema["data"]).get("title")
                                   if schema and schema["encoding"] == "jsonschema" else None)
    for group_opcode, start, length in groups:
        if data[start] != group_opcode:
            fail(f"{path}: summary offset for 0x{group_opcode:02x} points at 0x{data[start]:02x}")

    # The data section's CRC, kept in the data end record just before the summary.
    data_end = summary_start - 13
    if data[data_end] != 0x0F:
        fail(f"{path}: no data end record before the summary")
    data_crc = struct.unpack("<I", data[data_end + 9:data_end + 13])[0]
    if data_crc and zlib.crc32(data[:data_end]) != data_crc:
        fail(f"{path}: data section CRC mismatch")

    messages = []
    for chunk in chunk_indexes:
        if data[chunk["offset"]] != 0x06:
            fail(f"{path}: chunk index points at 0x{data[chunk['offset']]:02x}, not a chunk")
        r = Reader(data, chunk["offset"] + 9, chunk["offset"] + chunk["length"])
        r.u64(), r.u64()
        size, crc, compression = r.u64(), r.u32(), r.string()
        payload = r.take(r.u64())
        inner = zstandard.ZstdDecompressor().decompress(payload, max_output_size=size) if compression == "zstd" else payload
        if len(inner) != size or (crc and zlib.crc32(inner) != crc):
            fail(f"{path}: chunk at {chunk['offset']} fails its size or CRC")
        for cid, index_offset in chunk["indexes"].items():
            ir = Reader(data, index_offset + 9)
            if data[index_offset] != 0x07 or ir.u16() != cid:
                fail(f"{path}: message index at {index_offset} is not channel {cid}'s")
            for log_time, offset in ir.pairs(lambda x: x.u64(), lambda x: x.u64()):
                length = struct.unpack("<Q", inner[offset + 1:offset + 9])[0]
                m = Reader(inner, offset + 9, offset + 9 + length)
                if inner[offset] != 0x05 or m.u16() != cid:
                    fail(f"{path}: message index entry at {offset} is not a message of channel {cid}")
                sequence, t, _ = m.u32(), m.u64(), m.u64()
                if t != log_time:
                    fail(f"{path}: message at {offset}: log time {t}, its index says {log_time}")
                messages.append((log_time, chunk["offset"], offset, cid, m.take(m.end - m.at)))

    messages.sort(key=lambda m: m[:3])
    topics, image_payloads = {}, {}
    for _, _, _, cid, payload in messages:
        t = topics.setdefault(channels[cid]["topic"], {"count": 0, "bytes": 0, "crc": 0})
        t["count"] += 1
        t["bytes"] += len(payload)
        t["crc"] = zlib.crc32(payload, t["crc"])
        if channels[cid]["schema_name"] == "foxglove.CompressedImage" and channels[cid]["encoding"] == "json":
            image_payloads.setdefault(cid, []).append(payload)
    images = {channels[cid]["topic"]: image_digest(channels[cid], p) for cid, p in image_payloads.items()}
    print(json.dumps({"topics": topics,
                      "images": images,
                      "schemas": sorted({s["name"] for s in schemas.values()}),
                      "encodings": sorted({c["encoding"] for c in channels.values()}),
                      "statistics_message_count": statistics["message_count"] if statistics else None,
                      "chunks": len(chunk_indexes)}))


main(sys.argv[1])
