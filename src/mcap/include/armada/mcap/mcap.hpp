#pragma once

// MCAP files (https://mcap.dev/spec, major version 0) without DDS: a writer
// that produces chunked files (zstd or uncompressed) with message indexes and
// a summary section (schemas, channels, statistics, chunk indexes, summary
// offsets), so standard readers open and seek in them; and a reader for our
// own tools and tests, which also reads a file cut short (a killed recorder)
// up to its last complete chunk.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "armada/common/result.hpp"

namespace armada::mcap {

enum class Compression { zstd, none };

struct WriterOptions {
    Compression compression = Compression::zstd;  // of the chunks
    std::size_t chunk_size = 1024 * 1024;         // uncompressed bytes per chunk before it is written
    int zstd_level = 3;
    std::string profile;  // Header.profile; empty: none
    std::string library = "armada";
};

struct Statistics {
    std::uint64_t message_count = 0;
    std::uint16_t schema_count = 0;
    std::uint32_t channel_count = 0;
    std::uint32_t chunk_count = 0;
    std::uint64_t message_start_time = 0;
    std::uint64_t message_end_time = 0;
    std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

class Writer {
public:
    static Result<Writer> open(const std::string& path, WriterOptions options = {});
    Writer(Writer&& other) noexcept;
    Writer& operator=(Writer&& other) noexcept;
    Writer(const Writer&) = delete;
    Writer& operator=(const Writer&) = delete;
    ~Writer();  // closes (writes the summary) if still open

    Result<std::uint16_t> add_schema(const std::string& name, const std::string& encoding, const std::string& data);
    Result<std::uint16_t> add_channel(const std::string& topic, std::uint16_t schema_id,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata = {});
    Result<void> write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                       std::uint64_t publish_time, const std::uint8_t* data, std::size_t size);
    // The file synced to disk (each chunk is, when written: a killed writer
    // or a power cut keeps every complete chunk).
    Result<void> flush();
    // The open chunk written now, however small (and synced), so a slow
    // stream is on disk within the caller's period, not once 1 MiB filled.
    Result<void> write_pending_chunk() { return write_chunk(); }
    std::size_t pending_bytes() const { return chunk_.size(); }
    // The last chunk, the summary section and the footer.
    Result<Statistics> close();

    const Statistics& statistics() const { return stats_; }
    std::uint64_t bytes_written() const { return offset_; }

private:
    Writer() = default;
    struct Schema {
        std::uint16_t id;
        std::string name, encoding, data;
    };
    struct Channel {
        std::uint16_t id, schema_id;
        std::string topic, message_encoding;
        std::map<std::string, std::string> metadata;
    };
    struct ChunkIndex {
        std::uint64_t start_time, end_time, chunk_offset, chunk_length;
        std::map<std::uint16_t, std::uint64_t> index_offsets;
        std::uint64_t index_length, compressed_size, uncompressed_size;
    };
    Result<void> put(const std::string& bytes);
    Result<void> write_chunk();

    int fd_ = -1;
    bool failed_ = false;  // a write failed: the file was cut back to offset_ and takes nothing more
    std::string path_;
    WriterOptions options_;
    std::uint64_t offset_ = 0;
    std::uint32_t data_crc_ = 0;
    std::vector<Schema> schemas_;
    std::vector<Channel> channels_;
    std::vector<ChunkIndex> chunk_indexes_;
    Statistics stats_;
    // The open chunk: its records and, per channel, (log time, offset in the chunk).
    std::string chunk_;
    std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_messages_;
    std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
    bool closed_ = false;
};

struct Message {
    std::uint16_t channel_id = 0;
    std::uint32_t sequence = 0;
    std::uint64_t log_time = 0;
    std::uint64_t publish_time = 0;
    std::vector<std::uint8_t> data;
};

struct ChannelInfo {
    std::uint16_t id = 0;
    std::uint16_t schema_id = 0;
    std::string topic;
    std::string message_encoding;
    std::map<std::string, std::string> metadata;
};

struct SchemaInfo {
    std::uint16_t id = 0;
    std::string name;
    std::string encoding;
    std::string data;
};

struct FileContents {
    std::map<std::uint16_t, SchemaInfo> schemas;
    std::map<std::uint16_t, ChannelInfo> channels;
    std::vector<Message> messages;         // in file order
    std::optional<Statistics> statistics;  // from the summary; none when the file was cut short
    std::uint32_t chunks = 0;
    bool complete = false;   // footer and trailing magic found, CRCs checked
    std::string truncation;  // why reading stopped early, empty when complete
};

// A message as the streaming reader hands it over: data points into the
// chunk being read, valid during the call only.
struct MessageView {
    std::uint16_t channel_id = 0;
    std::uint32_t sequence = 0;
    std::uint64_t log_time = 0;
    std::uint64_t publish_time = 0;
    const std::uint8_t* data = nullptr;
    std::size_t size = 0;
};

struct Visitor {
    std::function<void(const SchemaInfo&)> on_schema;    // each time one is read (again in the summary)
    std::function<void(const ChannelInfo&)> on_channel;  // likewise; before the channel's first message
    std::function<void(const MessageView&)> on_message;  // in file order
};

struct ReadStatus {
    std::optional<Statistics> statistics;  // from the summary; none when the file was cut short
    std::uint32_t chunks = 0;
    bool complete = false;   // footer and trailing magic found, CRCs checked
    std::string truncation;  // why reading stopped early, empty when complete
};

// Reads the file record by record, holding one chunk at a time (so a
// recording of any size reads in bounded memory), and hands each schema,
// channel and message to the visitor. A file cut short yields what its
// complete chunks hold (complete = false, truncation says where); a file
// that is not MCAP, or whose chunk fails its CRC, is an Error naming the
// file and offset, after the records before it were handed over.
Result<ReadStatus> read_stream(const std::string& path, const Visitor& visitor);

// read_stream() into memory, for small files and tests.
Result<FileContents> read_file(const std::string& path);

}  // namespace armada::mcap
