// The zarr reader and the ReplayBuffer layout: what the writer writes reads
// back exactly, raw or Blosc-compressed; broken stores fail with the file named.

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "armada/zarr/replay_buffer.hpp"
#include "process.hpp"

namespace fs = std::filesystem;
using namespace armada;

namespace {

// Two episodes of 3 and 2 rows of 4 x 5 images whose bytes encode row and camera.
std::string write_buffer(const std::string& name, zarr::Compression compression) {
    const std::string dir = test::scratch_dir(name) + "/buffer.zarr";
    auto writer = zarr::ReplayBufferWriter::create(dir, {{"producer", "test"}}, {compression, 2, 3});
    REQUIRE(writer.ok());
    for (int r = 0; r < 5; ++r) {
        std::vector<std::uint8_t> side(4 * 5 * 3, static_cast<std::uint8_t>(10 + r));
        std::vector<std::uint8_t> wrist(4 * 5 * 3, static_cast<std::uint8_t>(100 + r));
        zarr::ReplayRow row;
        row.side = side.data();
        row.wrist = wrist.data();
        row.tcp_pose = {0.1 * r, 0.2, 0.3, 1, 0, 0, 0, -1, 0};
        row.gripper = r % 2;
        row.action = {0.1 * r + 0.01, 0.2, 0.3, 1, 0, 0, 0, -1, 0, 1.0};
        row.action_mode = r < 3 ? 0 : 3;
        row.step = r;
        REQUIRE(writer->append(row, 4, 5).ok());
        if (r == 2 || r == 4) writer->end_episode({{"episode", r}});
    }
    const std::vector<float> weights{1, 1, 1, 2, 2};
    REQUIRE(writer->finish(&weights).ok());
    return dir;
}

}  // namespace

TEST_CASE("a replay buffer reads back as written, raw and blosc-compressed") {
    for (auto compression : {zarr::Compression::none, zarr::Compression::blosc_zstd}) {
        const auto dir = write_buffer(compression == zarr::Compression::none ? "zarr-raw" : "zarr-blosc", compression);
        auto buffer = zarr::read_replay_buffer(dir);
        REQUIRE(buffer.ok());
        CHECK(buffer->rows == 5);
        CHECK(buffer->height == 4);
        CHECK(buffer->width == 5);
        CHECK(buffer->episode_ends == std::vector<std::int64_t>{3, 5});
        CHECK(buffer->side[4 * 5 * 3 * 4] == 14);  // row 4's first byte
        CHECK(buffer->wrist[4 * 5 * 3 * 2 + 7] == 102);
        CHECK(buffer->tcp_pose[9 * 3] == Approx(0.3));
        CHECK(buffer->action[10 * 4 + 9] == 1.0);
        CHECK(buffer->gripper == std::vector<double>{0, 1, 0, 1, 0});
        CHECK(buffer->action_mode == std::vector<std::int64_t>{0, 0, 0, 3, 3});
        CHECK(buffer->sample_weight == std::vector<float>{1, 1, 1, 2, 2});
        REQUIRE(buffer->episodes.is_array());
        CHECK(buffer->episodes.size() == 2);
    }
}

TEST_CASE("replay buffers join episode by episode, filling modes and weights a part lacks") {
    auto first = zarr::read_replay_buffer(write_buffer("zarr-join-a", zarr::Compression::none));
    auto second = zarr::read_replay_buffer(write_buffer("zarr-join-b", zarr::Compression::none));
    REQUIRE(first.ok());
    REQUIRE(second.ok());
    second->action_mode.clear();  // as a demonstrations buffer without modes or weights
    second->sample_weight.clear();
    zarr::ReplayBuffer joined;
    REQUIRE(zarr::append_buffer(joined, std::move(first).value()).ok());
    REQUIRE(zarr::append_buffer(joined, std::move(second).value()).ok());
    CHECK(joined.rows == 10);
    CHECK(joined.episode_ends == std::vector<std::int64_t>{3, 5, 8, 10});
    CHECK(joined.action_mode == std::vector<std::int64_t>{0, 0, 0, 3, 3, 1, 1, 1, 1, 1});
    CHECK(joined.sample_weight == std::vector<float>{1, 1, 1, 2, 2, 1, 1, 1, 1, 1});
    CHECK(joined.side.size() == 10 * 4 * 5 * 3);
    CHECK(joined.side[4 * 5 * 3 * 9] == 14);  // the second part's row 4
    CHECK(joined.tcp_pose.size() == 10 * 9);
    CHECK(joined.episodes.size() == 4);

    auto other = zarr::read_replay_buffer(write_buffer("zarr-join-c", zarr::Compression::none));
    REQUIRE(other.ok());
    other->height = 8;
    const auto refused = zarr::append_buffer(joined, std::move(other).value());
    REQUIRE_FALSE(refused.ok());
    CHECK_THAT(refused.error().message, Catch::Contains("5x8"));
    CHECK(joined.rows == 10);
}

TEST_CASE("arrays written by python3-zarr read back: nested chunk keys, blosc, missing chunks, fill values") {
    const std::string dir = test::scratch_dir("zarr-python");
    const std::string script = dir + "/write.py";
    std::ofstream(script)
        << "import sys, numpy as np, zarr\n"
           "from numcodecs import Blosc\n"
           "root = sys.argv[1]\n"
           "a = zarr.open(root + '/nested', mode='w', shape=(5, 2, 3), chunks=(2, 2, 3), dtype='<f4',\n"
           "              compressor=Blosc(cname='lz4'), dimension_separator='/')\n"
           "a[:] = np.arange(30, dtype='<f4').reshape(5, 2, 3)\n"
           "b = zarr.open(root + '/sparse', mode='w', shape=(4,), chunks=(2,), dtype='<i8', fill_value=0)\n"
           "b[0:2] = [7, 8]\n"
           "c = zarr.open(root + '/filled', mode='w', shape=(4,), chunks=(2,), dtype='<i8', fill_value=-1)\n"
           "c[0:2] = [7, 8]\n"
           "print('ok')\n";
    const auto written = test::run_program(ARMADA_DEBIAN_PYTHON, {script, dir}, std::chrono::seconds(120));
    INFO(written.out << written.err);
    REQUIRE(written.exit_code == 0);

    auto nested = zarr::read_zarr_array(dir + "/nested");
    REQUIRE(nested.ok());
    CHECK(nested->shape == std::vector<std::size_t>{5, 2, 3});
    auto values = zarr::to_doubles(*nested, "nested");
    REQUIRE(values.ok());
    for (std::size_t k = 0; k < 30; ++k) CHECK(values.value()[k] == static_cast<double>(k));

    auto sparse = zarr::read_zarr_array(dir + "/sparse");
    REQUIRE(sparse.ok());
    auto integers = zarr::to_integers(*sparse, "sparse");
    REQUIRE(integers.ok());
    CHECK(integers.value() == std::vector<std::int64_t>{7, 8, 0, 0});  // the unwritten chunk is its fill value

    auto filled = zarr::read_zarr_array(dir + "/filled");
    REQUIRE_FALSE(filled.ok());
    CHECK_THAT(filled.error().message, Catch::Contains("filled/1") && Catch::Contains("fill_value -1"));
}

TEST_CASE("a broken replay buffer is refused with the array named") {
    const auto dir = write_buffer("zarr-broken", zarr::Compression::blosc_zstd);
    SECTION("a missing array") {
        fs::remove_all(dir + "/data/action");
        auto buffer = zarr::read_replay_buffer(dir);
        REQUIRE_FALSE(buffer.ok());
        CHECK_THAT(buffer.error().message, Catch::Contains("data/action"));
    }
    SECTION("a corrupt chunk") {
        std::ofstream(dir + "/data/tcp_pose/0.0", std::ios::trunc) << "not blosc";
        auto buffer = zarr::read_replay_buffer(dir);
        REQUIRE_FALSE(buffer.ok());
        CHECK_THAT(buffer.error().message, Catch::Contains("data/tcp_pose/0.0"));
    }
    SECTION("metadata that is not JSON") {
        std::ofstream(dir + "/data/gripper/.zarray", std::ios::trunc) << "{";
        auto buffer = zarr::read_replay_buffer(dir);
        REQUIRE_FALSE(buffer.ok());
        CHECK_THAT(buffer.error().message, Catch::Contains("data/gripper/.zarray"));
    }
    SECTION("episode ends that do not cover the rows") {
        const std::string ends = dir + "/meta/episode_ends";
        fs::remove_all(ends);
        auto writer = zarr::ZarrArray::create(ends, "<i8", {}, 2, zarr::Compression::none);
        REQUIRE(writer.ok());
        const std::int64_t values[2] = {3, 4};
        REQUIRE(writer->append(values, 2).ok());
        REQUIRE(writer->close().ok());
        auto buffer = zarr::read_replay_buffer(dir);
        REQUIRE_FALSE(buffer.ok());
        CHECK_THAT(buffer.error().message, Catch::Contains("episode_ends"));
    }
    SECTION("a shape claiming far more than memory holds, and a chunk file larger than its chunk") {
        const std::string meta = dir + "/data/tcp_pose/.zarray";
        std::stringstream read;
        read << std::ifstream(meta).rdbuf();
        const std::string text = read.str();
        auto huge = nlohmann::json::parse(text);
        huge["shape"][0] = std::uint64_t{1} << 40;
        std::ofstream(meta, std::ios::trunc) << huge.dump();
        auto array = zarr::read_zarr_array(dir + "/data/tcp_pose");
        REQUIRE_FALSE(array.ok());
        CHECK_THAT(array.error().message, Catch::Contains("too large to read"));
        std::ofstream(meta, std::ios::trunc) << text;
        std::ofstream(dir + "/data/tcp_pose/0.0", std::ios::trunc) << std::string(1 << 20, 'x');
        array = zarr::read_zarr_array(dir + "/data/tcp_pose");
        REQUIRE_FALSE(array.ok());
        CHECK_THAT(array.error().message, Catch::Contains("data/tcp_pose/0.0") && Catch::Contains("more than the"));
        fs::create_directories(dir + "/odd/.zarray");
        CHECK_THAT(zarr::read_zarr_array(dir + "/odd").error().message, Catch::Contains("not a regular file"));
    }
    SECTION("not a folder") {
        auto buffer = zarr::read_replay_buffer(dir + "/nothing-here");
        REQUIRE_FALSE(buffer.ok());
        CHECK_THAT(buffer.error().message, Catch::Contains("nothing-here"));
    }
}
