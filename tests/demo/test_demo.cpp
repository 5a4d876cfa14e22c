// `armada demo` as the README runs it, made short: the fleet's processes come
// up, run, stop cleanly; the summary it prints is what `armada analyze` finds
// in the recording the demo made, and its detection figures are the counts
// worked out here from the ground truth the robots stored (episode.json);
// its recording holds every camera frame again where Foxglove's image panel
// finds it, as an independent MCAP reader (tests/record/read_mcap.py) sees.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "armada/common/estimate.hpp"
#include "armada/dds/topics.hpp"
#include "armada/episode_store/episode_store.hpp"
#include "armada/messages/schemas.hpp"
#include "armada/recording/recording.hpp"
#include "domains.hpp"
#include "process.hpp"

namespace episode_store = armada::episode_store;

namespace {
using namespace std::chrono_literals;
using armada::test::run_armada;
}  // namespace

TEST_CASE("a short demo run stops cleanly and its summary agrees with its own recording") {
    const std::string dir = armada::test::scratch_dir("demo-run");
    // The default learned policy, trained tiny here into the test's own cache.
    const auto demo = run_armada({"demo",
                                  "--robots",
                                  "3",
                                  "--episodes",
                                  "2",
                                  "--tasks",
                                  "pick_place",
                                  "--duration",
                                  "120",
                                  "--rate",
                                  "20",
                                  "--policy-demos",
                                  "8",
                                  "--policy-epochs",
                                  "2",
                                  "--cache",
                                  dir + "/cache",
                                  "--output",
                                  dir + "/out",
                                  "--domain",
                                  std::to_string(armada::test::domain::demo_run),
                                  "--json"},
                                 300s);
    INFO(demo.err);
    REQUIRE(demo.exit_code == 0);
    const auto summary = nlohmann::json::parse(demo.out);
    for (const char* key : {"success_rate", "tpr", "tnr", "accuracy", "weighted_accuracy", "intervention_rate",
                            "operator_occupancy", "operator_labels", "tpr_interval"}) {
        CHECK(summary.contains(key));
    }
    CHECK(summary["labels"] == "ground_truth");
    std::ifstream robot_config(dir + "/out/robot_1.yaml");
    std::stringstream config;
    config << robot_config.rdbuf();
    CHECK_THAT(config.str(),
               Catch::Contains("kind: torchscript") && Catch::Contains(dir + "/cache/policies/pick_place-"));

    // The ground truth as the robots stored it, counted here.
    int failures = 0, successes = 0, true_positives = 0, false_positives = 0, done = 0;
    auto folders = armada::episode_store::list_store_episodes(dir + "/out/store");
    REQUIRE(folders.ok());
    for (const auto& folder : folders.value()) {
        auto log = armada::episode_store::read_episode(folder);
        REQUIRE(log.ok());
        if (!log->summary) continue;  // stopped mid-episode: no truth
        const auto& e = *log->summary;
        INFO(folder << ": " << e.dump());
        REQUIRE(e.contains("policy_would_succeed"));
        const bool alerted = !e["alerts"].empty();
        if (e["policy_would_succeed"].get<bool>()) {
            ++successes;
            false_positives += alerted ? 1 : 0;
        } else {
            ++failures;
            true_positives += alerted ? 1 : 0;
        }
        done += e["task_done"].get<bool>() ? 1 : 0;
        // The robot's own verdict is only the simulation's success check; a failure is a person's call.
        if (e["verdict_source"] == e["robot_id"]) {
            CHECK((e["verdict"] == "success" || e["verdict"] == "none"));
        }
    }
    CHECK(summary["episodes"] == failures + successes);
    CHECK(summary["failures"] == failures);
    CHECK(summary["successes"] == successes);
    CHECK(summary["true_positives"] == true_positives);
    CHECK(summary["false_positives"] == false_positives);
    const auto rate = [](int part, int whole) {
        return whole == 0 ? nlohmann::json(nullptr) : nlohmann::json(double(part) / whole);
    };
    CHECK(summary["tpr"] == rate(true_positives, failures));
    CHECK(summary["tnr"] == rate(successes - false_positives, successes));
    CHECK(summary["policy_success_rate"] == rate(successes, failures + successes));
    CHECK(summary["success_rate"] == rate(done, failures + successes));
    if (failures > 0) {
        const auto interval = armada::wilson(true_positives, failures);
        CHECK(summary["tpr_interval"]["low"].get<double>() == Approx(interval.low));
        CHECK(summary["tpr_interval"]["high"].get<double>() == Approx(interval.high));
    }
    std::ifstream saved(dir + "/out/summary.json");
    CHECK(nlohmann::json::parse(saved) == summary);
    CHECK(summary["episodes"].get<int>() >= 1);
    CHECK(std::filesystem::exists(dir + "/out/report.html"));
    CHECK(std::filesystem::exists(dir + "/out/dataset.zarr/meta/episode_ends/.zarray"));

    // The same numbers from the recording alone (one task: its group is the fleet).
    const auto analysis = run_armada({"analyze", dir + "/out/recordings", "--json"}, 60s);
    REQUIRE(analysis.exit_code == 0);
    const auto a = nlohmann::json::parse(analysis.out);
    REQUIRE(a["ground_truth"].size() == 1);
    REQUIRE(a["operator_labels"].size() == 1);
    const std::vector<std::pair<std::string, std::string>> same{{"tpr", "tpr"},
                                                                {"tnr", "tnr"},
                                                                {"accuracy", "accuracy"},
                                                                {"weighted_accuracy", "weighted_accuracy"},
                                                                {"policy_success_rate", "success_rate"},
                                                                {"success_rate", "final_success_rate"},
                                                                {"episodes", "episodes"}};
    for (const auto& [mine, theirs] : same) {
        INFO(mine);
        CHECK(summary[mine] == a["ground_truth"][0][theirs]);
        CHECK(summary["operator_labels"][mine] == a["operator_labels"][0][theirs]);
    }
    CHECK(summary["intervention_rate"] == a["fleet"]["human_intervention_rate"]);
    CHECK(summary["recorded_episodes"] == a["episodes"].size());
    CHECK(summary["operator_occupancy"] == a["fleet"]["occupancy"]);
    // Every process stopped: its log ends with the service's own stop, not a kill.
    std::ifstream record_log(dir + "/out/logs/record.log");
    std::ostringstream log;
    log << record_log.rdbuf();
    CHECK_THAT(log.str(), Catch::Contains("messages"));

    // Each robot's two cameras as foxglove.CompressedImage channels: one JPEG per observation, the robot's own
    // frames byte for byte, at the observation's time.
    const auto files = armada::recording::recording_files({dir + "/out/recordings"});
    REQUIRE(files.ok());
    REQUIRE(files->size() == 1);
    armada::test::Process reader("/usr/bin/python3", {ARMADA_SOURCE_DIR "/tests/record/read_mcap.py", files->front()});
    REQUIRE(reader.wait(120s) == 0);
    const auto independent = nlohmann::json::parse(reader.stdout_text());
    const auto& images = independent["images"];
    auto recording = armada::recording::load(files.value());
    REQUIRE(recording.ok());
    struct Expected {
        int count = 0;
        uLong crc[2] = {crc32(0, nullptr, 0), crc32(0, nullptr, 0)};
        std::set<std::string> sizes[2];
        std::int64_t first_stamp = 0;
    };
    std::map<std::string, Expected> expected;
    for (const auto& o : recording->observations) {
        auto& e = expected[o.msg.robot_id().to_string()];
        if (e.count++ == 0) e.first_stamp = o.msg.stamp_ns();
        int camera = 0;
        for (const auto* image : {&o.msg.side_cam(), &o.msg.wrist_cam()}) {
            e.crc[camera] = crc32(e.crc[camera], image->data().data(), static_cast<uInt>(image->data().size()));
            e.sizes[camera].insert(std::to_string(image->width()) + "x" + std::to_string(image->height()));
            ++camera;
        }
    }
    REQUIRE(expected.size() == 3);
    CHECK(images.size() == 6);
    for (const auto& [robot, e] : expected) {
        int camera = 0;
        for (const char* name : {"side_cam", "wrist_cam"}) {
            const std::string topic = "armada/" + robot + "/" + name;
            INFO(topic);
            REQUIRE(images.contains(topic));
            const auto& channel = images[topic];
            CHECK(channel["schema_title"] == "foxglove.CompressedImage");
            CHECK(channel["count"] == e.count);
            CHECK(channel["jpeg"] == e.count);
            CHECK(channel["crc"] == e.crc[camera]);
            CHECK(channel["sizes"] == nlohmann::json(e.sizes[camera]));
            CHECK(channel["frame_ids"] == nlohmann::json::array({robot + "/" + name}));
            CHECK(channel["first_stamp_ns"] == e.first_stamp);
            ++camera;
        }
    }

    // The demo's Foxglove layout names channels the recording has, and fields their types have.
    std::ifstream layout_file(dir + "/out/foxglove_layout.json");
    REQUIRE(layout_file);
    const auto layout = nlohmann::json::parse(layout_file);
    std::map<std::string, std::string> type_of;
    for (const auto& topic : armada::dds::topic_catalogue()) type_of[topic.name] = topic.type_name;
    int paths = 0;
    for (const auto& [id, panel] : layout["configById"].items()) {
        INFO(id);
        if (panel.contains("imageMode")) CHECK(images.contains(panel["imageMode"]["imageTopic"]));
        for (const auto& p : panel.value("paths", nlohmann::json::array())) {
            const std::string value = p["value"];
            INFO(value);
            const std::string topic = value.substr(0, value.find('{'));
            REQUIRE(independent["topics"].contains(topic));
            REQUIRE(independent["topics"][topic]["count"].get<int>() > 0);
            const std::string idl = armada::messages::schema_text(type_of.at(topic));
            std::vector<std::string> fields{value.substr(value.rfind('.') + 1)};
            for (std::size_t at = value.find('{'); at != std::string::npos; at = value.find('{', at + 1)) {
                fields.push_back(value.substr(at + 1, value.find("==", at) - at - 1));
            }
            for (const auto& field : fields) CHECK_THAT(idl, Catch::Contains(" " + field + ";"));
            ++paths;
        }
    }
    CHECK(paths == 3 * 2 + 3 + 3 + 1 + 3);  // λ and Λ per robot, modes, queue, operator states, operator counts
}
