// MCAP reading, record by record, of a cut file too, up to its last complete chunk.

#include <fmt/format.h>
#include <zstd.h>

#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>

#include "armada/common/input_file.hpp"
#include "records.hpp"

namespace armada::mcap {

using namespace detail;

namespace {

// armada writes chunks of a few MiB; anything claiming more is refused before allocating.
constexpr std::uint64_t max_chunk_bytes = std::uint64_t{1} << 30;
constexpr std::uint64_t max_record_bytes = max_chunk_bytes + (std::uint64_t{1} << 20);

// Schema, channel and message records, inside a chunk or outside.
void read_data_record(std::uint8_t opcode, In& in, const Visitor& visitor) {
    switch (opcode) {
        case op_schema: {
            SchemaInfo s;
            s.id = in.integer<std::uint16_t>();
            s.name = in.string();
            s.encoding = in.string();
            s.data = in.string();
            if (!in.failed && visitor.on_schema) visitor.on_schema(s);
            return;
        }
        case op_channel: {
            ChannelInfo c;
            c.id = in.integer<std::uint16_t>();
            c.schema_id = in.integer<std::uint16_t>();
            c.topic = in.string();
            c.message_encoding = in.string();
            c.metadata = in.string_map();
            if (!in.failed && visitor.on_channel) visitor.on_channel(c);
            return;
        }
        case op_message: {
            MessageView m;
            m.channel_id = in.integer<std::uint16_t>();
            m.sequence = in.integer<std::uint32_t>();
            m.log_time = in.integer<std::uint64_t>();
            m.publish_time = in.integer<std::uint64_t>();
            if (!in.failed && visitor.on_message) {
                m.data = in.data + in.at;
                m.size = in.size - in.at;
                visitor.on_message(m);
            }
            return;
        }
        default: return;
    }
}

struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};

class RecordFile {
public:
    RecordFile(std::FILE* file, std::uint64_t size) : file_(file), size_(size) {}
    std::uint64_t offset() const { return offset_; }
    std::uint64_t left() const { return size_ - offset_; }
    bool read(void* into, std::size_t n) {
        if (std::fread(into, 1, n, file_.get()) != n) return false;
        offset_ += n;
        return true;
    }

private:
    std::unique_ptr<std::FILE, FileCloser> file_;
    std::uint64_t size_;
    std::uint64_t offset_ = 0;
};

Result<void> read_chunk(const std::string& path, std::uint64_t at, In& in, const Visitor& visitor) {
    in.integer<std::uint64_t>();  // message start and end time
    in.integer<std::uint64_t>();
    const auto uncompressed_size = in.integer<std::uint64_t>();
    const auto crc = in.integer<std::uint32_t>();
    const std::string compression = in.string();
    const auto payload_size = in.integer<std::uint64_t>();
    if (in.failed || !in.need(payload_size)) {
        return Error{fmt::format("{}: chunk at offset {} is malformed", path, at)};
    }
    std::string decompressed;
    const char* payload = reinterpret_cast<const char*>(in.data + in.at);
    std::string_view records(payload, payload_size);
    if (compression == "zstd") {
        if (uncompressed_size > max_chunk_bytes) {
            return Error{
                fmt::format("{}: chunk at offset {} claims {} bytes uncompressed, more than the {} "
                            "a chunk may hold",
                            path, at, uncompressed_size, max_chunk_bytes)};
        }
        decompressed.resize(uncompressed_size);
        const std::size_t n = ZSTD_decompress(decompressed.data(), decompressed.size(), payload, payload_size);
        if (ZSTD_isError(n) || n != uncompressed_size) {
            return Error{fmt::format("{}: chunk at offset {} does not decompress: {}", path, at,
                                     ZSTD_isError(n) ? ZSTD_getErrorName(n) : "wrong size")};
        }
        records = decompressed;
    } else if (!compression.empty()) {
        return Error{fmt::format("{}: chunk at offset {} uses compression '{}', which armada does not read", path, at,
                                 compression)};
    }
    if (crc != 0 && crc32_of(records) != crc) {
        return Error{fmt::format("{}: chunk at offset {} fails its CRC (corrupted)", path, at)};
    }
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(records.data());
    std::size_t inner = 0;
    while (records.size() - inner >= 9) {
        In rh{bytes + inner, 9};
        const auto op = rh.integer<std::uint8_t>();
        const auto len = rh.integer<std::uint64_t>();
        if (len > records.size() - inner - 9) {
            return Error{fmt::format("{}: chunk at offset {} holds a record past its end", path, at)};
        }
        In r{bytes + inner + 9, static_cast<std::size_t>(len)};
        read_data_record(op, r, visitor);
        inner += 9 + len;
    }
    return success();
}

}  // namespace

Result<ReadStatus> read_stream(const std::string& path, const Visitor& visitor) {
    auto size = input_file_size(path, std::numeric_limits<std::uintmax_t>::max());
    if (!size) {
        return Error{fmt::format("{}: {}", path, size.error().message)};
    }
    std::FILE* opened = std::fopen(path.c_str(), "rb");
    if (opened == nullptr) {
        return Error{fmt::format("{}: cannot read (missing or not readable)", path)};
    }
    RecordFile file(opened, size.value());
    char head_magic[magic_size];
    if (!file.read(head_magic, magic_size) || std::memcmp(head_magic, magic, magic_size) != 0) {
        return Error{fmt::format("{}: not an MCAP file (the magic bytes are missing)", path)};
    }
    ReadStatus status;
    std::vector<std::uint8_t> body;
    while (true) {
        const std::uint64_t at = file.offset();
        std::uint8_t head_bytes[9];
        if (file.left() < 9 || !file.read(head_bytes, 9)) {
            status.truncation = fmt::format("cut short at offset {}: no record header", at);
            return status;
        }
        In head{head_bytes, 9};
        const auto opcode = head.integer<std::uint8_t>();
        const auto length = head.integer<std::uint64_t>();
        if (length > file.left()) {
            status.truncation = fmt::format(
                "cut short at offset {}: record 0x{:02x} of {} bytes runs past the end "
                "({} bytes left)",
                at, opcode, length, file.left());
            return status;
        }
        if (length > max_record_bytes) {
            return Error{
                fmt::format("{}: record 0x{:02x} at offset {} claims {} bytes, more than the {} a record may "
                            "hold",
                            path, opcode, at, length, max_record_bytes)};
        }
        body.resize(length);
        if (!file.read(body.data(), body.size())) {
            // Shorter now than when it was opened (a writer cutting a failed write back).
            status.truncation = fmt::format("cut short at offset {}: record 0x{:02x} ends early", at, opcode);
            return status;
        }
        In in{body.data(), body.size()};
        if (opcode == op_footer) {
            char tail[magic_size];
            status.complete =
                file.left() == magic_size && file.read(tail, magic_size) && std::memcmp(tail, magic, magic_size) == 0;
            if (!status.complete) {
                status.truncation = fmt::format("the footer at offset {} is not followed by the closing magic", at);
            }
            return status;
        }
        if (opcode == op_chunk) {
            if (auto read = read_chunk(path, at, in, visitor); !read) {
                return read.error();
            }
            ++status.chunks;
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
            if (!in.failed) status.statistics = s;
        } else {
            // Schemas and channels outside chunks, and again in the summary (the same by id).
            read_data_record(opcode, in, visitor);
        }
        if (in.failed) {
            return Error{fmt::format("{}: record 0x{:02x} at offset {} is malformed", path, opcode, at)};
        }
        // A chunk's buffer is not kept for the small records after it.
        if (body.capacity() > (std::size_t{16} << 20)) {
            body = {};
        }
    }
}

Result<FileContents> read_file(const std::string& path) {
    FileContents out;
    Visitor visitor;
    visitor.on_schema = [&](const SchemaInfo& s) { out.schemas[s.id] = s; };
    visitor.on_channel = [&](const ChannelInfo& c) { out.channels[c.id] = c; };
    visitor.on_message = [&](const MessageView& m) {
        out.messages.push_back({m.channel_id, m.sequence, m.log_time, m.publish_time, {m.data, m.data + m.size}});
    };
    auto status = read_stream(path, visitor);
    if (!status) {
        return status.error();
    }
    out.statistics = std::move(status->statistics);
    out.chunks = status->chunks;
    out.complete = status->complete;
    out.truncation = std::move(status->truncation);
    return out;
}

}  // namespace armada::mcap
