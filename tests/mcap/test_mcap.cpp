// MCAP files: what the writer produces round-trips bit for bit, is laid out
// as the spec says (checked record by record from the raw bytes), and a cut
// or corrupted file is read as far as it is whole or refused with a clear error.

#include <catch2/catch.hpp>

#include <cstring>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <set>

#include "armada/mcap/mcap.hpp"
#include "process.hpp"

namespace {

namespace mcap = armada::mcap;

struct Written {
    std::string path;
    std::vector<mcap::Message> messages;
    mcap::Statistics stats;
};

Written write_sample(const std::string& name, mcap::Compression compression, std::size_t chunk_size) {
    Written w;
    w.path = armada::test::scratch_dir("mcap-" + name) + "/sample.mcap";
    mcap::WriterOptions options;
    options.compression = compression;
    options.chunk_size = chunk_size;
    auto writer = mcap::Writer::open(w.path, options);
    REQUIRE(writer.ok());
    const auto observation =
        writer->add_schema("armada::msg::Observation", "omgidl", "struct Observation { long step; };");
    const auto state = writer->add_schema("armada::msg::RobotState", "omgidl", "struct RobotState { long step; };");
    REQUIRE(observation.ok());
    REQUIRE(state.ok());
    const auto a = writer->add_channel("armada/observation", observation.value(), "cdr", {{"qos", "best_effort"}});
    const auto b = writer->add_channel("armada/robot_state", state.value(), "cdr");
    const auto c = writer->add_channel("armada/robot_state_2", state.value(), "cdr");
    REQUIRE(a.ok());
    std::mt19937 rng(7);
    for (std::uint32_t n = 0; n < 3000; ++n) {
        mcap::Message m;
        m.channel_id = n % 3 == 0 ? a.value() : (n % 3 == 1 ? b.value() : c.value());
        m.sequence = n;
        m.log_time = 1'000'000'000ULL + n * 1000ULL;
        m.publish_time = m.log_time - 17;
        m.data.resize(rng() % 700);
        for (auto& byte : m.data) byte = static_cast<std::uint8_t>(rng());
        REQUIRE(writer->write(m.channel_id, m.sequence, m.log_time, m.publish_time, m.data.data(), m.data.size()).ok());
        w.messages.push_back(std::move(m));
    }
    auto closed = writer->close();
    REQUIRE(closed.ok());
    w.stats = closed.value();
    return w;
}

std::vector<std::uint8_t> bytes_of(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::uint64_t le(const std::vector<std::uint8_t>& b, std::size_t at, int size) {
    std::uint64_t v = 0;
    for (int i = 0; i < size; ++i) v |= static_cast<std::uint64_t>(b[at + static_cast<std::size_t>(i)]) << (8 * i);
    return v;
}

void check_same(const std::vector<mcap::Message>& got, const std::vector<mcap::Message>& expected) {
    REQUIRE(got.size() <= expected.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
        CHECK(got[i].channel_id == expected[i].channel_id);
        CHECK(got[i].sequence == expected[i].sequence);
        CHECK(got[i].log_time == expected[i].log_time);
        CHECK(got[i].publish_time == expected[i].publish_time);
        CHECK(got[i].data == expected[i].data);
    }
}

}  // namespace

TEST_CASE("an MCAP file round-trips every message bit for bit, zstd-chunked and uncompressed") {
    for (const auto compression : {mcap::Compression::zstd, mcap::Compression::none}) {
        const std::string name = compression == mcap::Compression::zstd ? "zstd" : "none";
        INFO(name);
        const auto w = write_sample("roundtrip-" + name, compression, 32 * 1024);
        auto read = mcap::read_file(w.path);
        REQUIRE(read.ok());
        CHECK(read->complete);
        REQUIRE(read->messages.size() == w.messages.size());
        check_same(read->messages, w.messages);
        REQUIRE(read->statistics.has_value());
        CHECK(read->statistics->message_count == 3000);
        CHECK(read->statistics->channel_count == 3);
        CHECK(read->statistics->schema_count == 2);
        CHECK(read->statistics->chunk_count == read->chunks);
        CHECK(read->chunks > 10);
        CHECK(read->statistics->channel_message_counts.at(0) == 1000);
        CHECK(read->channels.at(0).topic == "armada/observation");
        CHECK(read->channels.at(0).metadata.at("qos") == "best_effort");
        CHECK(read->schemas.at(1).encoding == "omgidl");
    }
}

TEST_CASE("the file is laid out as the MCAP spec says: magic, footer, summary offsets, chunk and message indexes") {
    const auto w = write_sample("layout", mcap::Compression::zstd, 32 * 1024);
    const auto b = bytes_of(w.path);
    const std::vector<std::uint8_t> magic{0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
    REQUIRE(std::equal(magic.begin(), magic.end(), b.begin()));
    REQUIRE(std::equal(magic.begin(), magic.end(), b.end() - 8));
    CHECK(b[8] == 0x01);  // the header first
    const std::size_t footer = b.size() - 8 - 29;
    REQUIRE(b[footer] == 0x02);
    REQUIRE(le(b, footer + 1, 8) == 20);
    const std::uint64_t summary_start = le(b, footer + 9, 8);
    const std::uint64_t offsets_start = le(b, footer + 17, 8);
    CHECK(b[summary_start] == 0x03);       // schemas lead the summary
    CHECK(b[summary_start - 13] == 0x0F);  // data end just before it (opcode, length 4, crc)
    // Every summary offset names a group that starts with records of its opcode.
    std::size_t at = offsets_start;
    std::set<int> groups;
    while (at < footer) {
        REQUIRE(b[at] == 0x0E);
        const int opcode = b[at + 9];
        const std::uint64_t group_start = le(b, at + 10, 8);
        CHECK(b[group_start] == opcode);
        groups.insert(opcode);
        at += 9 + le(b, at + 1, 8);
    }
    CHECK(groups == std::set<int>{0x03, 0x04, 0x08, 0x0B});
    // Every chunk index points at a chunk record, and its message indexes at 0x07 records of their channel.
    at = summary_start;
    int chunk_indexes = 0;
    while (at < offsets_start) {
        const std::uint64_t length = le(b, at + 1, 8);
        if (b[at] == 0x08) {
            ++chunk_indexes;
            const std::uint64_t chunk = le(b, at + 9 + 16, 8);
            CHECK(b[chunk] == 0x06);
            const std::uint64_t map_bytes = le(b, at + 9 + 32, 4);
            for (std::size_t e = 0; e < map_bytes; e += 10) {
                const auto channel = le(b, at + 9 + 36 + e, 2);
                const auto index = le(b, at + 9 + 36 + e + 2, 8);
                CHECK(b[index] == 0x07);
                CHECK(le(b, index + 9, 2) == channel);
            }
        }
        at += 9 + length;
    }
    CHECK(chunk_indexes == static_cast<int>(w.stats.chunk_count));
}

TEST_CASE("a file cut short is read up to its last complete chunk, and corruption is refused with its offset") {
    const auto w = write_sample("cut", mcap::Compression::zstd, 32 * 1024);
    const auto whole = bytes_of(w.path);
    auto read = mcap::read_file(w.path);
    REQUIRE(read.ok());
    const std::string dir = std::filesystem::path(w.path).parent_path().string();
    for (const double fraction : {0.3, 0.55, 0.9}) {
        INFO(fraction);
        const std::string cut = dir + "/cut.mcap";
        const auto keep = static_cast<std::size_t>(static_cast<double>(whole.size()) * fraction);
        std::ofstream(cut, std::ios::binary)
            .write(reinterpret_cast<const char*>(whole.data()), static_cast<long>(keep));
        auto partial = mcap::read_file(cut);
        REQUIRE(partial.ok());
        CHECK_FALSE(partial->complete);
        CHECK_THAT(partial->truncation, Catch::Contains("cut short at offset"));
        CHECK(partial->messages.size() > 0);
        CHECK(partial->messages.size() < w.messages.size());
        check_same(partial->messages, w.messages);  // a prefix, every message intact
    }
    // A flipped byte inside the first chunk's payload.
    auto corrupted = whole;
    corrupted[200] ^= 0x55;
    const std::string bad = dir + "/corrupted.mcap";
    std::ofstream(bad, std::ios::binary)
        .write(reinterpret_cast<const char*>(corrupted.data()), static_cast<long>(corrupted.size()));
    auto refused = mcap::read_file(bad);
    REQUIRE_FALSE(refused.ok());
    CHECK_THAT(refused.error().message, Catch::Contains(bad + ": chunk at offset"));
    const std::string not_mcap = dir + "/not.mcap";
    std::ofstream(not_mcap) << "hello";
    auto no = mcap::read_file(not_mcap);
    REQUIRE_FALSE(no.ok());
    CHECK(no.error().message == not_mcap + ": not an MCAP file (the magic bytes are missing)");
    CHECK(mcap::read_file("/dev/zero").error().message == "/dev/zero: not a regular file");

    // A chunk that claims a terabyte uncompressed is refused before anything is allocated.
    auto crafted = whole;
    std::size_t at = 8;  // past the magic: opcode (1), length (8), content
    while (crafted[at] != 0x06) {
        std::uint64_t length = 0;
        std::memcpy(&length, &crafted[at + 1], 8);
        at += 9 + length;
        REQUIRE(at < crafted.size());
    }
    const std::uint64_t terabyte = std::uint64_t{1} << 40;
    std::memcpy(&crafted[at + 9 + 16], &terabyte, 8);  // after the message start and end times
    const std::string claims = dir + "/claims.mcap";
    std::ofstream(claims, std::ios::binary)
        .write(reinterpret_cast<const char*>(crafted.data()), static_cast<long>(crafted.size()));
    auto oversized = mcap::read_file(claims);
    REQUIRE_FALSE(oversized.ok());
    CHECK_THAT(oversized.error().message, Catch::Contains("claims 1099511627776 bytes uncompressed, more than the"));
}

TEST_CASE("a writer refuses an unwritable path and unknown channels with errors naming them") {
    auto nowhere = mcap::Writer::open("/nonexistent/dir/x.mcap");
    REQUIRE_FALSE(nowhere.ok());
    CHECK_THAT(nowhere.error().message, Catch::StartsWith("/nonexistent/dir/x.mcap: cannot create"));
    auto writer = mcap::Writer::open(armada::test::scratch_dir("mcap-refuse") + "/x.mcap");
    REQUIRE(writer.ok());
    const std::uint8_t byte = 1;
    CHECK_FALSE(writer->write(3, 0, 1, 1, &byte, 1).ok());
    CHECK_FALSE(writer->add_channel("t", 9, "cdr").ok());
}
