#include "armada/mcap/mcap.hpp"

#include <fmt/format.h>
#include <zlib.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

namespace armada::mcap {

namespace {

constexpr char magic[] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr std::size_t magic_size = sizeof(magic);

enum Opcode : std::uint8_t {
    op_header = 0x01,
    op_footer = 0x02,
    op_schema = 0x03,
    op_channel = 0x04,
    op_message = 0x05,
    op_chunk = 0x06,
    op_message_index = 0x07,
    op_chunk_index = 0x08,
    op_statistics = 0x0B,
    op_summary_offset = 0x0E,
    op_data_end = 0x0F,
};

std::uint32_t crc32_of(const std::string& bytes, std::uint32_t crc = 0) {
    return static_cast<std::uint32_t>(
        ::crc32(crc, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

// Little-endian serialisation of the spec's primitive types.
struct Out {
    std::string bytes;
    template <class T>
    void integer(T value) {
        for (std::size_t i = 0; i < sizeof(T); ++i) {
            bytes.push_back(static_cast<char>((static_cast<std::uint64_t>(value) >> (8 * i)) & 0xff));
        }
    }
    void string(const std::string& s) {
        integer<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
        bytes += s;
    }
    void string_map(const std::map<std::string, std::string>& m) {
        Out entries;
        for (const auto& [k, v] : m) {
            entries.string(k);
            entries.string(v);
        }
        integer<std::uint32_t>(static_cast<std::uint32_t>(entries.bytes.size()));
        bytes += entries.bytes;
    }
    void offset_map(const std::map<std::uint16_t, std::uint64_t>& m) {
        integer<std::uint32_t>(static_cast<std::uint32_t>(m.size() * 10));
        for (const auto& [k, v] : m) {
            integer(k);
            integer(v);
        }
    }
};

std::string record(Opcode opcode, const std::string& content) {
    Out out;
    out.integer<std::uint8_t>(opcode);
    out.integer<std::uint64_t>(content.size());
    return out.bytes + content;
}

// Reading: a cursor that refuses to run past its end.
struct In {
    const std::uint8_t* data;
    std::size_t size;
    std::size_t at = 0;
    bool failed = false;

    bool need(std::size_t n) {
        if (size - at < n) {
            failed = true;
        }
        return !failed;
    }
    template <class T>
    T integer() {
        if (!need(sizeof(T))) return T{};
        std::uint64_t v = 0;
        for (std::size_t i = 0; i < sizeof(T); ++i) {
            v |= static_cast<std::uint64_t>(data[at + i]) << (8 * i);
        }
        at += sizeof(T);
        return static_cast<T>(v);
    }
    std::string string() {
        const auto n = integer<std::uint32_t>();
        if (!need(n)) return {};
        std::string s(reinterpret_cast<const char*>(data + at), n);
        at += n;
        return s;
    }
    std::map<std::string, std::string> string_map() {
        const auto n = integer<std::uint32_t>();
        const std::size_t end = at + n;
        std::map<std::string, std::string> m;
        if (!need(n)) return m;
        while (at < end && !failed) {
            auto k = string();
            m[k] = string();
        }
        return m;
    }
    std::map<std::uint16_t, std::uint64_t> offset_map() {
        const auto n = integer<std::uint32_t>();
        std::map<std::uint16_t, std::uint64_t> m;
        if (!need(n)) return m;
        const std::size_t end = at + n;
        while (at < end && !failed) {
            const auto k = integer<std::uint16_t>();
            m[k] = integer<std::uint64_t>();
        }
        return m;
    }
};

}  // namespace

// ---------------------------------------------------------------- writing

Result<Writer> Writer::open(const std::string& path, WriterOptions options) {
    Writer w;
    w.path_ = path;
    w.options_ = std::move(options);
    w.file_ = std::fopen(path.c_str(), "wb");
    if (w.file_ == nullptr) {
        return Error{fmt::format("{}: cannot create: {}", path, std::strerror(errno))};
    }
    Out header;
    header.string(w.options_.profile);
    header.string(w.options_.library);
    if (auto put = w.put(std::string(magic, magic_size) + record(op_header, header.bytes)); !put) {
        return put.error();
    }
    return w;
}

Writer::Writer(Writer&& other) noexcept { *this = std::move(other); }

Writer& Writer::operator=(Writer&& other) noexcept {
    if (this != &other) {
        file_ = std::exchange(other.file_, nullptr);
        path_ = std::move(other.path_);
        options_ = std::move(other.options_);
        offset_ = other.offset_;
        data_crc_ = other.data_crc_;
        schemas_ = std::move(other.schemas_);
        channels_ = std::move(other.channels_);
        chunk_indexes_ = std::move(other.chunk_indexes_);
        stats_ = std::move(other.stats_);
        chunk_ = std::move(other.chunk_);
        chunk_messages_ = std::move(other.chunk_messages_);
        chunk_start_ = other.chunk_start_;
        chunk_end_ = other.chunk_end_;
        closed_ = other.closed_;
    }
    return *this;
}

Writer::~Writer() {
    if (file_ != nullptr && !closed_) {
        (void)close();
    }
}

Result<void> Writer::put(const std::string& bytes) {
    if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
        return Error{fmt::format("{}: write failed at offset {}: {}", path_, offset_, std::strerror(errno))};
    }
    offset_ += bytes.size();
    return success();
}

Result<std::uint16_t> Writer::add_schema(const std::string& name, const std::string& encoding,
                                         const std::string& data) {
    const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);  // 0 means "no schema"
    schemas_.push_back({id, name, encoding, data});
    Out content;
    content.integer(id);
    content.string(name);
    content.string(encoding);
    content.string(data);
    chunk_ += record(op_schema, content.bytes);
    ++stats_.schema_count;
    return id;
}

Result<std::uint16_t> Writer::add_channel(const std::string& topic, std::uint16_t schema_id,
                                          const std::string& message_encoding,
                                          const std::map<std::string, std::string>& metadata) {
    if (schema_id > schemas_.size()) {
        return Error{fmt::format("{}: channel '{}' names schema {}, which was not added", path_, topic, schema_id)};
    }
    const auto id = static_cast<std::uint16_t>(channels_.size());
    channels_.push_back({id, schema_id, topic, message_encoding, metadata});
    Out content;
    content.integer(id);
    content.integer(schema_id);
    content.string(topic);
    content.string(message_encoding);
    content.string_map(metadata);
    chunk_ += record(op_channel, content.bytes);
    ++stats_.channel_count;
    return id;
}

Result<void> Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                           std::uint64_t publish_time, const std::uint8_t* data, std::size_t size) {
    if (channel_id >= channels_.size()) {
        return Error{fmt::format("{}: message for channel {}, which was not added", path_, channel_id)};
    }
    if (chunk_messages_.empty()) {
        chunk_start_ = chunk_end_ = log_time;
    }
    chunk_start_ = std::min(chunk_start_, log_time);
    chunk_end_ = std::max(chunk_end_, log_time);
    chunk_messages_[channel_id].emplace_back(log_time, chunk_.size());
    Out content;
    content.integer(channel_id);
    content.integer(sequence);
    content.integer(log_time);
    content.integer(publish_time);
    content.bytes.append(reinterpret_cast<const char*>(data), size);
    chunk_ += record(op_message, content.bytes);
    if (stats_.message_count == 0) {
        stats_.message_start_time = stats_.message_end_time = log_time;
    }
    ++stats_.message_count;
    stats_.message_start_time = std::min(stats_.message_start_time, log_time);
    stats_.message_end_time = std::max(stats_.message_end_time, log_time);
    ++stats_.channel_message_counts[channel_id];
    if (chunk_.size() >= options_.chunk_size) {
        return write_chunk();
    }
    return success();
}

Result<void> Writer::write_chunk() {
    if (chunk_.empty()) {
        return success();
    }
    std::string payload = chunk_;
    if (options_.compression == Compression::zstd) {
        payload.resize(ZSTD_compressBound(chunk_.size()));
        const std::size_t n = ZSTD_compress(payload.data(), payload.size(), chunk_.data(), chunk_.size(),
                                            options_.zstd_level);
        if (ZSTD_isError(n)) {
            return Error{fmt::format("{}: zstd: {}", path_, ZSTD_getErrorName(n))};
        }
        payload.resize(n);
    }
    Out content;
    content.integer(chunk_start_);
    content.integer(chunk_end_);
    content.integer<std::uint64_t>(chunk_.size());
    content.integer<std::uint32_t>(crc32_of(chunk_));
    content.string(options_.compression == Compression::zstd ? "zstd" : "");
    content.integer<std::uint64_t>(payload.size());
    content.bytes += payload;
    ChunkIndex index{chunk_start_, chunk_end_, offset_, 0, {}, 0, payload.size(), chunk_.size()};
    const std::string chunk_record = record(op_chunk, content.bytes);
    index.chunk_length = chunk_record.size();
    std::string indexes;
    for (const auto& [channel, entries] : chunk_messages_) {
        index.index_offsets[channel] = offset_ + chunk_record.size() + indexes.size();
        Out m;
        m.integer(channel);
        m.integer<std::uint32_t>(static_cast<std::uint32_t>(entries.size() * 16));
        for (const auto& [time, at] : entries) {
            m.integer(time);
            m.integer(at);
        }
        indexes += record(op_message_index, m.bytes);
    }
    index.index_length = indexes.size();
    if (auto put_chunk = put(chunk_record + indexes); !put_chunk) {
        return put_chunk;
    }
    chunk_indexes_.push_back(std::move(index));
    ++stats_.chunk_count;
    chunk_.clear();
    chunk_messages_.clear();
    return flush();
}

Result<void> Writer::flush() {
    if (std::fflush(file_) != 0) {
        return Error{fmt::format("{}: flush failed: {}", path_, std::strerror(errno))};
    }
    return success();
}

Result<Statistics> Writer::close() {
    if (closed_) {
        return stats_;
    }
    closed_ = true;
    const auto fail = [&](const Error& e) -> Result<Statistics> {
        std::fclose(file_);
        file_ = nullptr;
        return e;
    };
    if (auto last = write_chunk(); !last) {
        return fail(last.error());
    }
    Out data_end;
    data_end.integer<std::uint32_t>(0);  // 0: the data section's CRC is not computed
    if (auto put_end = put(record(op_data_end, data_end.bytes)); !put_end) {
        return fail(put_end.error());
    }
    const std::uint64_t summary_start = offset_;
    std::string summary;
    std::vector<std::tuple<Opcode, std::uint64_t, std::uint64_t>> groups;
    const auto group = [&](Opcode opcode, const std::string& records) {
        if (!records.empty()) {
            groups.emplace_back(opcode, summary_start + summary.size(), records.size());
            summary += records;
        }
    };
    std::string schemas, channels, chunks;
    for (const auto& s : schemas_) {
        Out c;
        c.integer(s.id);
        c.string(s.name);
        c.string(s.encoding);
        c.string(s.data);
        schemas += record(op_schema, c.bytes);
    }
    for (const auto& ch : channels_) {
        Out c;
        c.integer(ch.id);
        c.integer(ch.schema_id);
        c.string(ch.topic);
        c.string(ch.message_encoding);
        c.string_map(ch.metadata);
        channels += record(op_channel, c.bytes);
    }
    Out st;
    st.integer(stats_.message_count);
    st.integer(stats_.schema_count);
    st.integer(stats_.channel_count);
    st.integer<std::uint32_t>(0);  // attachments
    st.integer<std::uint32_t>(0);  // metadata
    st.integer(stats_.chunk_count);
    st.integer(stats_.message_start_time);
    st.integer(stats_.message_end_time);
    st.offset_map(stats_.channel_message_counts);
    for (const auto& ci : chunk_indexes_) {
        Out c;
        c.integer(ci.start_time);
        c.integer(ci.end_time);
        c.integer(ci.chunk_offset);
        c.integer(ci.chunk_length);
        c.offset_map(ci.index_offsets);
        c.integer(ci.index_length);
        c.string(options_.compression == Compression::zstd ? "zstd" : "");
        c.integer(ci.compressed_size);
        c.integer(ci.uncompressed_size);
        chunks += record(op_chunk_index, c.bytes);
    }
    group(op_schema, schemas);
    group(op_channel, channels);
    group(op_statistics, record(op_statistics, st.bytes));
    group(op_chunk_index, chunks);
    const std::uint64_t summary_offset_start = summary_start + summary.size();
    std::string offsets;
    for (const auto& [opcode, start, length] : groups) {
        Out o;
        o.integer<std::uint8_t>(opcode);
        o.integer(start);
        o.integer(length);
        offsets += record(op_summary_offset, o.bytes);
    }
    Out footer_head;
    footer_head.integer<std::uint8_t>(op_footer);
    footer_head.integer<std::uint64_t>(20);
    footer_head.integer(summary_start);
    footer_head.integer(summary_offset_start);
    const std::uint32_t summary_crc = crc32_of(summary + offsets + footer_head.bytes);
    Out crc;
    crc.integer(summary_crc);
    if (auto put_summary = put(summary + offsets + footer_head.bytes + crc.bytes + std::string(magic, magic_size));
        !put_summary) {
        return fail(put_summary.error());
    }
    if (std::fclose(file_) != 0) {
        file_ = nullptr;
        return Error{fmt::format("{}: close failed: {}", path_, std::strerror(errno))};
    }
    file_ = nullptr;
    return stats_;
}

// ---------------------------------------------------------------- reading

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
        default:
            return false;
    }
}

}  // namespace

Result<FileContents> read_file(const std::string& path) {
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
            out.truncation = fmt::format("cut short at offset {}: record 0x{:02x} of {} bytes runs past the end "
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
