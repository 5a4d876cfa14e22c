// MCAP reading, of a cut file too, up to its last complete chunk.

#include <fmt/format.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include "armada/common/input_file.hpp"
#include "records.hpp"

namespace armada::mcap {

using namespace detail;

namespace {

// Schema, channel and message records, inside a chunk or outside.
bool read_data_record(std::uint8_t opcode, In& in, FileContents& out) {
    switch (opcode) {
        case op_schema: {
            SchemaInfo s;
            s.id = in.integer<std::uint16_t>();
            s.name = in.string();
            s.encoding = in.string();
            s.data = in.string();
            if (!in.failed) out.schemas[s.id] = s;
            return true;
        }
        case op_channel: {
            ChannelInfo c;
            c.id = in.integer<std::uint16_t>();
            c.schema_id = in.integer<std::uint16_t>();
            c.topic = in.string();
            c.message_encoding = in.string();
            c.metadata = in.string_map();
            if (!in.failed) out.channels[c.id] = c;
            return true;
        }
        case op_message: {
            Message m;
            m.channel_id = in.integer<std::uint16_t>();
            m.sequence = in.integer<std::uint32_t>();
            m.log_time = in.integer<std::uint64_t>();
            m.publish_time = in.integer<std::uint64_t>();
            if (!in.failed) {
                m.data.assign(in.data + in.at, in.data + in.size);
                out.messages.push_back(std::move(m));
            }
            return true;
        }
        default: return false;
    }
}

}  // namespace

Result<FileContents> read_file(const std::string& path) {
    // Read whole: bounded first (a recording is rotated far below this, see docs/record.md).
    constexpr std::uintmax_t max_file_bytes = std::uintmax_t{8} << 30;
    if (auto size = input_file_size(path, max_file_bytes); !size) {
        return Error{fmt::format("{}: {}", path, size.error().message)};
    }
    std::ifstream file(path, std::ios::binary);
    if (!file) {
        return Error{fmt::format("{}: cannot read (missing or not readable)", path)};
    }
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    if (bytes.size() < magic_size || std::memcmp(bytes.data(), magic, magic_size) != 0) {
        return Error{fmt::format("{}: not an MCAP file (the magic bytes are missing)", path)};
    }
    FileContents out;
    std::size_t at = magic_size;
    while (true) {
        if (bytes.size() - at < 9) {
            out.truncation = fmt::format("cut short at offset {}: no record header", at);
            return out;
        }
        In head{bytes.data() + at, 9};
        const auto opcode = head.integer<std::uint8_t>();
        const auto length = head.integer<std::uint64_t>();
        if (length > bytes.size() - at - 9) {
            out.truncation = fmt::format(
                "cut short at offset {}: record 0x{:02x} of {} bytes runs past the end "
                "({} bytes left)",
                at, opcode, length, bytes.size() - at - 9);
            return out;
        }
        In in{bytes.data() + at + 9, static_cast<std::size_t>(length)};
        if (opcode == op_footer) {
            const std::size_t end = at + 9 + length;
            out.complete = bytes.size() - end == magic_size && std::memcmp(bytes.data() + end, magic, magic_size) == 0;
            if (!out.complete) {
                out.truncation = fmt::format("the footer at offset {} is not followed by the closing magic", at);
            }
            return out;
        }
        if (opcode == op_chunk) {
            in.integer<std::uint64_t>();  // message start and end time
            in.integer<std::uint64_t>();
            const auto uncompressed_size = in.integer<std::uint64_t>();
            const auto crc = in.integer<std::uint32_t>();
            const std::string compression = in.string();
            const auto payload_size = in.integer<std::uint64_t>();
            if (in.failed || !in.need(payload_size)) {
                return Error{fmt::format("{}: chunk at offset {} is malformed", path, at)};
            }
            std::string records;
            const char* payload = reinterpret_cast<const char*>(in.data + in.at);
            if (compression.empty()) {
                records.assign(payload, payload_size);
            } else if (compression == "zstd") {
                // Bounded before allocating what the record claims (armada writes chunks of a few MB).
                constexpr std::uint64_t max_chunk_bytes = std::uint64_t{1} << 30;
                if (uncompressed_size > max_chunk_bytes) {
                    return Error{
                        fmt::format("{}: chunk at offset {} claims {} bytes uncompressed, more than the {} "
                                    "a chunk may hold",
                                    path, at, uncompressed_size, max_chunk_bytes)};
                }
                records.resize(uncompressed_size);
                const std::size_t n = ZSTD_decompress(records.data(), records.size(), payload, payload_size);
                if (ZSTD_isError(n) || n != uncompressed_size) {
                    return Error{fmt::format("{}: chunk at offset {} does not decompress: {}", path, at,
                                             ZSTD_isError(n) ? ZSTD_getErrorName(n) : "wrong size")};
                }
            } else {
                return Error{fmt::format("{}: chunk at offset {} uses compression '{}', which armada does not read",
                                         path, at, compression)};
            }
            if (crc != 0 && crc32_of(records) != crc) {
                return Error{fmt::format("{}: chunk at offset {} fails its CRC (corrupted)", path, at)};
            }
            std::size_t inner = 0;
            while (records.size() - inner >= 9) {
                In rh{reinterpret_cast<const std::uint8_t*>(records.data()) + inner, 9};
                const auto op = rh.integer<std::uint8_t>();
                const auto len = rh.integer<std::uint64_t>();
                if (len > records.size() - inner - 9) {
                    return Error{fmt::format("{}: chunk at offset {} holds a record past its end", path, at)};
                }
                In r{reinterpret_cast<const std::uint8_t*>(records.data()) + inner + 9, static_cast<std::size_t>(len)};
                read_data_record(op, r, out);
                inner += 9 + len;
            }
            ++out.chunks;
        } else if (opcode == op_statistics) {
            Statistics s;
            s.message_count = in.integer<std::uint64_t>();
            s.schema_count = in.integer<std::uint16_t>();
            s.channel_count = in.integer<std::uint32_t>();
            in.integer<std::uint32_t>();
            in.integer<std::uint32_t>();
            s.chunk_count = in.integer<std::uint32_t>();
            s.message_start_time = in.integer<std::uint64_t>();
            s.message_end_time = in.integer<std::uint64_t>();
            s.channel_message_counts = in.offset_map();
            if (!in.failed) out.statistics = s;
        } else {
            // Schemas and channels outside chunks, and again in the summary (the same by id).
            read_data_record(opcode, in, out);
        }
        if (in.failed) {
            return Error{fmt::format("{}: record 0x{:02x} at offset {} is malformed", path, opcode, at)};
        }
        at += 9 + length;
    }
}

}  // namespace armada::mcap
