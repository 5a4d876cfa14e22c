// `armada record` as a process beside a robot node: what the robot published
// is in the MCAP file bit for bit, with a Foxglove view of each camera frame
// and pose unless turned off; a SIGKILLed recorder's file reads up to
// its last chunk; an unwritable folder is reported while the recorder runs on.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "armada/dds/cdr.hpp"
#include "armada/dds/participant.hpp"
#include "armada/mcap/mcap.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
namespace msg = armada::msg;
using armada::test::Collector;
using armada::test::Process;
using armada::test::run_armada;

const std::string profile = "loopback-udp";

std::string make_demos(const std::string& dir) {
    const auto made = run_armada(
        {"sim", "demos", "--task", "pick_place", "--count", "12", "--seed", "1", "--output", dir + "/demos"}, 60s);
    REQUIRE(made.exit_code == 0);
    return dir + "/demos";
}

std::unique_ptr<Process> recorder(int domain, const std::string& output, std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"record",    "--output", output,  "--domain", std::to_string(domain),
                                  "--profile", profile,    "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(armada::test::armada_binary(), args);
}

std::unique_ptr<Process> robot(int domain, const std::string& demos, std::vector<std::string> extra) {
    std::vector<std::string> args{
        "robot",     "--id",  "r1",     "--task", "pick_place", "--demos", demos, "--domain", std::to_string(domain),
        "--profile", profile, "--seed", "1",      "--rate",     "50"};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(armada::test::armada_binary(), args);
}

std::vector<std::string> mcap_files(const std::string& dir) {
    std::vector<std::string> files;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        if (entry.path().extension() == ".mcap") files.push_back(entry.path().string());
    }
    std::sort(files.begin(), files.end());
    return files;
}

template <class T>
std::vector<T> decode(const armada::mcap::FileContents& contents, const std::string& topic) {
    std::vector<T> samples;
    for (const auto& m : contents.messages) {
        if (contents.channels.at(m.channel_id).topic != topic) continue;
        T sample;
        REQUIRE(armada::dds::decode_cdr(m.data.data(), m.data.size(), sample));
        samples.push_back(sample);
    }
    return samples;
}

}  // namespace

TEST_CASE("a recorded episode round-trips: every embedding and event the robot published is in the file, bit for bit") {
    const int domain = armada::test::domain::record_round_trip;
    const std::string dir = armada::test::scratch_dir("record-round-trip");
    const std::string demos = make_demos(dir);
    auto participant = armada::dds::Participant::create({domain, profile, "test observer"});
    REQUIRE(participant.ok());
    Collector<msg::PolicyEmbedding> embeddings(*participant.value());
    Collector<msg::EpisodeEvent> events(*participant.value());
    auto rec = recorder(domain, dir + "/out", {"--chunk-size-kb", "64"});
    auto node = robot(domain, demos, {"--episodes", "1"});
    REQUIRE(node->wait(60s) == 0);  // it waits for its reliable samples to be acknowledged
    REQUIRE(embeddings.wait_until([](const auto& e) { return e.size() >= 10; }, 10s));
    REQUIRE(events.wait_until([](const auto& e) { return e.size() >= 3; }, 10s));
    rec->interrupt();
    REQUIRE(rec->wait(30s) == 0);
    const auto summary = nlohmann::json::parse(rec->stdout_text());
    CHECK(summary["dropped_queue_full"] == 0);
    CHECK(summary["dropped_write_failed"] == 0);

    const auto files = mcap_files(dir + "/out");
    REQUIRE(files.size() == 1);
    auto contents = armada::mcap::read_file(files[0]);
    REQUIRE(contents.ok());
    CHECK(contents->complete);
    CHECK(contents->channels.size() == 21 + 3);  // every armada topic, and the robot's Foxglove views
    CHECK(contents->chunks > 1);
    std::map<std::string, std::string> views;  // topic -> schema
    std::map<std::uint16_t, std::uint64_t> counts;
    for (const auto& m : contents->messages) ++counts[m.channel_id];
    std::uint64_t observations = 0;
    for (const auto& [id, channel] : contents->channels) {
        if (channel.topic == "armada/observation") observations = counts[id];
    }
    for (const auto& [id, channel] : contents->channels) {
        if (channel.message_encoding == "json") {
            const auto& schema = contents->schemas.at(channel.schema_id);
            CHECK(schema.encoding == "jsonschema");
            CHECK(nlohmann::json::parse(schema.data)["title"] == schema.name);
            views[channel.topic] = schema.name;
            CHECK(counts[id] == observations);  // one of each per observation
            continue;
        }
        CHECK(channel.message_encoding == "cdr");
        const auto& schema = contents->schemas.at(channel.schema_id);
        CHECK(schema.encoding == "omgidl");
        const std::string short_name = schema.name.substr(schema.name.rfind(':') + 1);
        CHECK(schema.data.find("struct " + short_name + " {") != std::string::npos);
        CHECK(schema.data.find("struct EpisodeRef {") != std::string::npos);  // self-contained
    }
    CHECK(views == std::map<std::string, std::string>{{"armada/r1/side_cam", "foxglove.CompressedImage"},
                                                      {"armada/r1/wrist_cam", "foxglove.CompressedImage"},
                                                      {"armada/r1/ee_pose", "foxglove.PoseInFrame"}});
    CHECK(observations > 10);
    CHECK(decode<msg::PolicyEmbedding>(*contents, "armada/policy_embedding") == embeddings.samples());
    CHECK(decode<msg::EpisodeEvent>(*contents, "armada/episode_event") == events.samples());
    CHECK(contents->statistics->message_count == contents->messages.size());
    CHECK(summary["message_count"] == contents->messages.size());
}

TEST_CASE("a SIGKILLed recorder leaves a file readable up to its last complete chunk (one without Foxglove views)") {
    const int domain = armada::test::domain::record_killed;
    const std::string dir = armada::test::scratch_dir("record-killed");
    const std::string demos = make_demos(dir);
    auto participant = armada::dds::Participant::create({domain, profile, "test observer"});
    REQUIRE(participant.ok());
    Collector<msg::PolicyEmbedding> embeddings(*participant.value());
    auto rec = recorder(domain, dir + "/out", {"--chunk-size-kb", "16", "--no-foxglove"});
    auto node = robot(domain, demos, {});
    REQUIRE(embeddings.wait_until([](const auto& e) { return e.size() >= 60; }, 60s));
    rec->kill();
    const auto files = mcap_files(dir + "/out");
    REQUIRE(files.size() == 1);
    auto contents = armada::mcap::read_file(files[0]);
    REQUIRE(contents.ok());
    CHECK_FALSE(contents->complete);
    CHECK(contents->chunks > 0);
    for (const auto& [id, channel] : contents->channels) {
        CHECK(channel.message_encoding == "cdr");  // --no-foxglove: the armada topics alone
    }
    const auto recorded = decode<msg::PolicyEmbedding>(*contents, "armada/policy_embedding");
    REQUIRE(!recorded.empty());
    const auto published = embeddings.samples();
    for (std::size_t i = 0; i < recorded.size() && i < published.size(); ++i) {
        CHECK(recorded[i] == published[i]);  // the prefix that made it to disk, intact
    }
    node->interrupt();
    CHECK(node->wait(30s).has_value());
}

TEST_CASE("a slow stream is on disk within chunk_max_age_s: a SIGKILLed recorder keeps the few events it had") {
    const int domain = armada::test::domain::record_slow_stream;
    const std::string dir = armada::test::scratch_dir("record-slow-stream");
    auto participant = armada::dds::Participant::create({domain, profile, "test robot"});
    REQUIRE(participant.ok());
    auto writer = participant.value()->create_writer<msg::EpisodeEvent>();
    REQUIRE(writer.ok());
    auto rec = recorder(domain, dir + "/out", {"--topics", "armada/episode_event"});
    REQUIRE(writer->wait_for_matched(1, 30s));
    for (std::uint32_t step = 1; step <= 3; ++step) {
        msg::EpisodeEvent event;
        event.robot_id("r1");
        event.kind(msg::EVENT_EPISODE_START);
        event.step(step);
        REQUIRE(writer->write(event).ok());
    }
    // Three events fill no chunk: they reach the file when the chunk is 1 s old (the default), not at 1 MiB.
    const auto on_disk = [&] {
        const auto files = mcap_files(dir + "/out");
        if (files.size() != 1) return std::size_t{0};
        auto contents = armada::mcap::read_file(files[0]);
        return contents.ok() ? decode<msg::EpisodeEvent>(*contents, "armada/episode_event").size() : 0;
    };
    const auto until = std::chrono::steady_clock::now() + 20s;
    while (on_disk() < 3 && std::chrono::steady_clock::now() < until) {
        REQUIRE(rec->running());
        std::this_thread::sleep_for(100ms);
    }
    rec->kill();
    CHECK(on_disk() == 3);
}

TEST_CASE(
    "an unwritable output folder is reported while the recorder keeps running, and an unknown topic is a usage error") {
    const int domain = armada::test::domain::record_unwritable;
    auto rec = recorder(domain, "/proc/armada-cannot-write-here");
    const auto until = std::chrono::steady_clock::now() + 20s;
    while (rec->stderr_text().find("cannot create") == std::string::npos && std::chrono::steady_clock::now() < until) {
        REQUIRE(rec->running());
        std::this_thread::sleep_for(100ms);
    }
    CHECK_THAT(rec->stderr_text(), Catch::Contains("/proc/armada-cannot-write-here/armada_"));
    CHECK(rec->running());
    rec->interrupt();
    REQUIRE(rec->wait(30s) == 0);
    const auto summary = nlohmann::json::parse(rec->stdout_text());
    CHECK_THAT(summary["last_error"].get<std::string>(), Catch::Contains("cannot create"));

    const auto unknown =
        run_armada({"record", "--topics", "armada/telepathy", "--domain", std::to_string(domain)}, 20s);
    CHECK(unknown.exit_code == 2);
    CHECK_THAT(unknown.err, Catch::Contains("topics: 'armada/telepathy' is not an armada topic"));
}

TEST_CASE("`armada record layout` makes the shipped Foxglove layout, and refuses what a layout cannot hold") {
    const auto demo =
        run_armada({"record", "layout", "--robots", "robot_1", "robot_2", "robot_3", "--operators", "op1"}, 30s);
    REQUIRE(demo.exit_code == 0);
    std::ifstream shipped(ARMADA_SOURCE_DIR "/config/foxglove/armada_demo.json");
    REQUIRE(shipped);
    const auto layout = nlohmann::json::parse(demo.out);
    CHECK(layout == nlohmann::json::parse(shipped));
    CHECK(layout["configById"]["Image!wrist_cam"]["imageMode"]["imageTopic"] == "armada/robot_1/wrist_cam");
    // One λ/Λ plot per robot, each filtered to its robot.
    for (int r = 1; r <= 3; ++r) {
        const auto& paths = layout["configById"][fmt::format("Plot!index{}", r)]["paths"];
        REQUIRE(paths.size() == 2);
        CHECK(paths[0]["value"] ==
              fmt::format("armada/float_index{{robot_id=='robot_{}'}}{{detector=='float'}}.index", r));
    }
    CHECK(layout["configById"]["StateTransitions!modes"]["paths"].size() == 3);

    const auto camera = run_armada({"record", "layout", "--robots", "robot_1", "--camera", "robot_2"}, 30s);
    CHECK(camera.exit_code == 2);
    CHECK_THAT(camera.err, Catch::Contains("camera robot 'robot_2' is not one of the layout's robots"));
    const auto quoted = run_armada({"record", "layout", "--robots", "it's"}, 30s);
    CHECK(quoted.exit_code == 2);
    CHECK_THAT(quoted.err, Catch::Contains("'it's': an id a Foxglove message path cannot hold"));
    const auto nothing = run_armada({"record", "layout"}, 30s);
    CHECK(nothing.exit_code == 2);
    CHECK_THAT(nothing.err, Catch::Contains("--robots"));
    const std::string dir = armada::test::scratch_dir("record-layout");
    std::ofstream(dir + "/not.mcap") << "no MCAP here";
    const auto garbage = run_armada({"record", "layout", "--from", dir + "/not.mcap"}, 30s);
    CHECK(garbage.exit_code != 0);
    CHECK_THAT(garbage.err, Catch::Contains(dir + "/not.mcap"));
    const auto unwritable = run_armada({"record", "layout", "--robots", "r1", "--output", "/proc/no/layout.json"}, 30s);
    CHECK(unwritable.exit_code == 1);
    CHECK_THAT(unwritable.err, Catch::Contains("/proc/no/layout.json: cannot write the layout"));
}
