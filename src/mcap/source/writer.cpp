// MCAP writing: chunked, indexed, with a summary section.

#include <fmt/format.h>
#include <zstd.h>

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "armada/common/durable_file.hpp"
#include "records.hpp"

namespace armada::mcap {

using namespace detail;

Result<Writer> Writer::open(const std::string& path, WriterOptions options) {
    Writer w;
    w.path_ = path;
    w.options_ = std::move(options);
    w.fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (w.fd_ < 0) {
        return Error{fmt::format("{}: cannot create: {}", path, std::strerror(errno))};
    }
    // Named on disk before anything is written into it.
    if (auto synced = sync_directory(std::filesystem::path(path).parent_path().string()); !synced) {
        w.closed_ = true;  // no summary into a file without a header
        return synced.error();
    }
    Out header;
    header.string(w.options_.profile);
    header.string(w.options_.library);
    if (auto put = w.put(std::string(magic, magic_size) + record(op_header, header.bytes)); !put) {
        return put.error();
    }
    return w;
}

Writer::Writer(Writer&& other) noexcept {
    *this = std::move(other);
}

Writer& Writer::operator=(Writer&& other) noexcept {
    if (this != &other) {
        if (fd_ >= 0) {
            ::close(fd_);
        }
        fd_ = std::exchange(other.fd_, -1);
        failed_ = other.failed_;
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
    if (fd_ >= 0 && !closed_) {
        (void)close();
    }
    if (fd_ >= 0) {
        ::close(fd_);
    }
}

Result<void> Writer::put(const std::string& bytes) {
    if (failed_) {
        return Error{fmt::format("{}: an earlier write failed; the file ends at offset {}", path_, offset_)};
    }
    if (const int error = write_fully(fd_, bytes.data(), bytes.size()); error != 0) {
        // Cut back to the last whole record: readers then stop cleanly
        // after the last complete chunk, and nothing later lands at an
        // offset the summary would not know.
        failed_ = true;
        const bool cut = ::ftruncate(fd_, static_cast<off_t>(offset_)) == 0;
        return Error{fmt::format("{}: write failed at offset {}: {}{}", path_, offset_, std::strerror(error),
                                 cut ? "" : " (and the partial record could not be cut off)")};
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
        const std::size_t n =
            ZSTD_compress(payload.data(), payload.size(), chunk_.data(), chunk_.size(), options_.zstd_level);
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
    return sync_file(fd_, path_);
}

Result<Statistics> Writer::close() {
    if (closed_) {
        return stats_;
    }
    closed_ = true;
    const auto fail = [&](const Error& e) -> Result<Statistics> {
        ::close(fd_);
        fd_ = -1;
        return e;
    };
    if (failed_) {
        return fail(
            Error{fmt::format("{}: not closed with a summary: an earlier write failed; it reads up to "
                              "offset {}",
                              path_, offset_)});
    }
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
    if (auto synced = sync_file(fd_, path_); !synced) {
        return fail(synced.error());
    }
    if (::close(fd_) != 0) {
        fd_ = -1;
        return Error{fmt::format("{}: close failed: {}", path_, std::strerror(errno))};
    }
    fd_ = -1;
    return stats_;
}

}  // namespace armada::mcap
