// A simulated session recorded end to end (FLOAT service, dispatcher, a
// simulated operator, two robot nodes and the recorder, all processes):
// an MCAP reader written independently from the spec (read_mcap.py) reads
// every message bit for bit as armada's reader does; `armada analyze` tells
// the episodes the robots stored; exports from the recording and from the
// robots' stores agree; the expert libraries built from either are identical.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <zlib.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "armada/dds/participant.hpp"
#include "armada/episode_store/episode_store.hpp"
#include "armada/mcap/mcap.hpp"
#include "collector.hpp"
#include "domains.hpp"
#include "fleet_cell.hpp"
#include "process.hpp"

namespace episode_store = armada::episode_store;

namespace {

using namespace std::chrono_literals;
namespace msg = armada::msg;
using armada::test::Process;
using armada::test::run_armada;

const std::string profile = "loopback";

std::unique_ptr<Process> armada_process(std::vector<std::string> args) {
    return std::make_unique<Process>(armada::test::armada_binary(), std::move(args));
}

nlohmann::json run_json(const std::vector<std::string>& args) {
    const auto run = run_armada(args, 120s);
    INFO(fmt::format("armada {}: {}", fmt::join(args, " "), run.err));
    REQUIRE(run.exit_code == 0);
    return nlohmann::json::parse(run.out);
}

// Per topic: count, bytes and the CRC-32 of the payloads in log-time order, as read_mcap.py reports them.
nlohmann::json topic_digest(const armada::mcap::FileContents& contents) {
    std::vector<const armada::mcap::Message*> messages;
    for (const auto& m : contents.messages) messages.push_back(&m);
    std::stable_sort(messages.begin(), messages.end(), [](auto* a, auto* b) { return a->log_time < b->log_time; });
    nlohmann::json topics = nlohmann::json::object();
    for (const auto* m : messages) {
        auto& t = topics[contents.channels.at(m->channel_id).topic];
        if (t.is_null()) t = {{"count", 0}, {"bytes", 0}, {"crc", 0}};
        t["count"] = t["count"].get<std::uint64_t>() + 1;
        t["bytes"] = t["bytes"].get<std::uint64_t>() + m->data.size();
        t["crc"] = crc32(t["crc"].get<std::uint32_t>(), m->data.data(), static_cast<uInt>(m->data.size()));
    }
    return topics;
}

std::string file_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
}

}  // namespace

TEST_CASE(
    "a recorded simulated session reads back through an independent MCAP reader, analyses and exports like the robots' "
    "stores") {
    const int domain = armada::test::domain::record_session;
    const std::string dir = armada::test::scratch_dir("record-session");
    armada::test::write_fleet_cell(dir, domain, profile);

    auto participant = armada::dds::Participant::create({domain, profile, "test observer"});
    REQUIRE(participant.ok());
    armada::test::Collector<msg::ThresholdState> thresholds(*participant.value());
    armada::test::Collector<msg::OperatorStatus> operators(*participant.value());
    auto probe = participant.value()->create_writer<msg::ServiceStatus>();
    REQUIRE(probe.ok());
    const std::vector<std::string> dds{"--domain", std::to_string(domain), "--profile", profile};
    auto with_dds = [&](std::vector<std::string> args) {
        args.insert(args.end(), dds.begin(), dds.end());
        return args;
    };
    auto recorder = armada_process(with_dds({"record", "--output", dir + "/out", "--chunk-size-kb", "256", "--json"}));
    auto service = armada_process({"float", "serve", "--config", dir + "/float.yaml"});
    auto dispatcher = armada_process({"dispatch", "--config", dir + "/dispatch.yaml"});
    auto op = armada_process(with_dds({"operator", "--headless", "--simulated", "--id", "op1"}));
    REQUIRE(probe->wait_for_matched(1, 30s));  // the recorder subscribes every topic before it matches
    REQUIRE(thresholds.wait_until([](const auto& t) { return !t.empty(); }, 30s));
    REQUIRE(operators.wait_until([](const auto& o) { return !o.empty(); }, 30s));

    const std::vector<std::string> robot_common{
        "robot",       "--task", "pick_place", "--demos", dir + "/demos",         "--data-dir", dir + "/store",
        "--max-steps", "160",    "--rate",     "20",      "--wait-for-observers", "1",          "--json"};
    auto robot = [&](std::vector<std::string> extra) {
        auto args = with_dds(robot_common);
        args.insert(args.end(), extra.begin(), extra.end());
        return armada_process(args);
    };
    auto r1 = robot({"--id", "r1", "--seed", "100", "--force-failure", "knock_over", "--episodes", "1"});
    auto r2 = robot({"--id", "r2", "--seed", "300", "--episodes", "2", "--policy-version", "v2"});  // never alerted
    REQUIRE(r1->wait(150s) == 0);
    REQUIRE(r2->wait(150s) == 0);
    recorder->interrupt();
    REQUIRE(recorder->wait(30s) == 0);
    CHECK(nlohmann::json::parse(recorder->stdout_text())["dropped_queue_full"] == 0);

    std::vector<std::string> files;
    for (const auto& entry : std::filesystem::directory_iterator(dir + "/out")) files.push_back(entry.path().string());
    REQUIRE(files.size() == 1);

    // The independent reader reaches every message through the indexes, bit for bit.
    Process reader("/usr/bin/python3", {ARMADA_SOURCE_DIR "/tests/record/read_mcap.py", files[0]});
    REQUIRE(reader.wait(120s) == 0);
    const auto independent = nlohmann::json::parse(reader.stdout_text());
    auto contents = armada::mcap::read_file(files[0]);
    REQUIRE(contents.ok());
    CHECK(independent["topics"] == topic_digest(contents.value()));
    CHECK(independent["statistics_message_count"] == contents->messages.size());
    // armada's own types in cdr; the Foxglove views of the camera frames and poses in json.
    CHECK(independent["encodings"] == nlohmann::json::array({"cdr", "json"}));
    CHECK(independent["topics"]["armada/observation"]["count"].get<int>() > 100);

    // The analysis tells the episodes the robots stored.
    std::map<std::pair<std::string, int>, armada::episode_store::EpisodeLog> stored;
    for (const std::string robot_id : {"r1", "r2"}) {
        for (const auto& folder : armada::episode_store::list_episodes(dir + "/store", robot_id)) {
            auto log = armada::episode_store::read_episode(folder);
            REQUIRE(log.ok());
            REQUIRE(log->summary.has_value());
            stored.emplace(std::pair{robot_id, log->header["episode"].get<int>()}, std::move(log).value());
        }
    }
    REQUIRE(stored.size() == 3);
    const auto analysis = run_json({"analyze", dir + "/out", "--json"});
    REQUIRE(analysis["episodes"].size() == 3);
    int alerts = 0;
    for (const auto& e : analysis["episodes"]) {
        const auto& log = stored.at({e["robot_id"].get<std::string>(), e["episode"].get<int>()});
        INFO(e.dump());
        CHECK(e["verdict"] == log.summary->at("verdict"));
        CHECK(e["steps"] == log.steps.size());
        CHECK(e["rewound_steps"] == log.rewound.size());
        CHECK(e["alerts"].size() == log.summary->at("alerts").size());
        if (e["robot_id"] == "r2") CHECK(e["alerts"].empty());  // v2 never alerts
        const auto human = std::count_if(log.steps.begin(), log.steps.end(), [](const auto& s) {
            return s.source != armada::episode_store::ControlSource::robot;
        });
        CHECK(e["human_steps"] == human);
        alerts += static_cast<int>(e["alerts"].size());
    }
    CHECK(alerts >= 1);  // the forced failure
    // One group per policy version: r1's v1 episode, r2's two on v2.
    int labelled_or_not = 0;
    int with_truth = 0;
    for (const auto& group : analysis["operator_labels"]) {
        labelled_or_not += group["episodes"].get<int>() + group["unlabelled"].get<int>();
    }
    for (const auto& group : analysis["ground_truth"]) with_truth += group["episodes"].get<int>();
    CHECK(analysis["ground_truth"].size() == 2);
    CHECK(labelled_or_not == 3);
    CHECK(with_truth == 3);
    CHECK(analysis["fleet"]["served"].get<int>() >= 1);

    // The same rows from the recording as from the stores.
    const auto from_recording = run_json({"export", dir + "/out", "--output", dir + "/recorded.zarr", "--json"});
    const auto from_store =
        run_json({"export", "--from-store", dir + "/store", "--output", dir + "/stored.zarr", "--json"});
    CHECK(from_recording["left_out"].empty());
    CHECK(from_recording["episodes"] == 3);
    CHECK(from_recording["rows"] == from_store["rows"]);
    CHECK(from_recording["rows_per_mode"] == from_store["rows_per_mode"]);

    // Expert libraries from either source (r2's undisturbed episodes) hold the same embeddings, bit for bit.
    const auto lib_recorded = run_json({"float", "build-library", dir + "/out", "--task", "pick_place",
                                        "--policy-version", "v2", "--output", dir + "/lib-recorded", "--json"});
    const auto lib_stored = run_json({"float", "build-library", "--from-store", dir + "/store", "--task", "pick_place",
                                      "--policy-version", "v2", "--output", dir + "/lib-stored", "--json"});
    CHECK(lib_recorded["demonstrations"] == lib_stored["demonstrations"]);
    CHECK(lib_recorded["demonstrations"].get<int>() >= 1);
    for (const auto& entry : std::filesystem::directory_iterator(dir + "/lib-stored")) {
        if (entry.path().extension() != ".npy") continue;
        CHECK(file_bytes(entry.path()) == file_bytes(dir + "/lib-recorded/" + entry.path().filename().string()));
    }
}
