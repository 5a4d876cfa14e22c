// `armada export` and `armada float build-library` as processes, on the same
// episode hand-built twice — as a recording and as a robot's episode store —
// read back by python3-zarr, numcodecs, python3-h5py and numpy
// (check_export.py) against values worked out by hand.
//
// The episode (r1 #0, pick_place v1): steps 0-4 under the policy, each moving
// x by 0.01; an alert rewinds to step 2; op1 drives steps 3-5 (x 0.05, 0.07,
// 0.08) and the episode closes with success. Rows pair the observation after
// step t with the action of step t+1: five rows, targets x 0.01, 0.02, 0.05,
// 0.07, 0.08, modes robot, robot -> PRE_INTV (one pre-intervention step),
// intervention x 3. Step 0 is observed twice; the later view is the row's.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>

#include "armada/episode_store/episode_store.hpp"
#include "armada/recording/recording.hpp"
#include "process.hpp"
#include "recording_builder.hpp"

namespace episode_store = armada::episode_store;

namespace {

using namespace std::chrono_literals;
namespace msg = armada::msg;
using armada::test::run_armada;

struct ObservedStep {
    std::uint32_t segment, step;
    double x, displacement, gripper_command;
    std::uint8_t mode;
    cv::Vec3b bgr;
};

// Step 0 twice (the later view counts), steps 1-4, the rewind to 2, steps 3-5 by the operator.
const std::vector<ObservedStep> observed{
    {0, 0, 0.00, 0.00, 0.0, 1, {10, 20, 200}}, {0, 0, 0.00, 0.00, 0.0, 1, {200, 20, 10}},
    {0, 1, 0.01, 0.01, 0.0, 1, {20, 200, 20}}, {0, 2, 0.02, 0.01, 1.0, 1, {90, 90, 90}},
    {0, 3, 0.03, 0.01, 1.0, 1, {0, 0, 250}},   {0, 4, 0.04, 0.01, 1.0, 1, {250, 250, 0}},
    {1, 2, 0.02, 0.01, 1.0, 1, {90, 90, 90}},  {1, 3, 0.05, 0.03, 1.0, 3, {0, 128, 255}},
    {1, 4, 0.07, 0.02, 0.0, 3, {255, 0, 128}}, {1, 5, 0.08, 0.01, 0.0, 3, {60, 180, 60}}};

std::vector<std::uint8_t> jpeg_of(cv::Vec3b bgr) {
    std::vector<std::uint8_t> bytes;
    cv::imencode(".jpg", cv::Mat(24, 32, CV_8UC3, cv::Scalar(bgr[0], bgr[1], bgr[2])), bytes,
                 {cv::IMWRITE_JPEG_QUALITY, 95});
    return bytes;
}

msg::EpisodeRef episode() {
    msg::EpisodeRef ref;
    ref.task("pick_place");
    ref.policy_version("v1");
    ref.episode(0);
    return ref;
}

msg::EpisodeEvent event(msg::EpisodeEventKind kind, msg::Verdict verdict, const std::string& source) {
    msg::EpisodeEvent e;
    e.robot_id("r1");
    e.episode(episode());
    e.kind(kind);
    e.verdict(verdict);
    e.source_id(source);
    return e;
}

void write_recording(const std::string& path) {
    armada::test::RecordingBuilder out(path);
    std::uint64_t t = 1'000'000'000;
    out.add(event(msg::EVENT_EPISODE_START, msg::VERDICT_NONE, "r1"), t++);
    for (const auto& o : observed) {
        msg::Observation obs;
        obs.robot_id("r1");
        obs.episode(episode());
        obs.segment(o.segment);
        obs.step(o.step);
        obs.stamp_ns(static_cast<std::int64_t>(t));
        obs.ee_pose().position({o.x, 0.0, 0.1});
        obs.ee_pose().rot6d({1, 0, 0, 0, 1, 0});
        obs.action({o.displacement, 0.0, 0.0, o.gripper_command});
        obs.action_mode(o.mode);
        msg::CompressedImage image;
        image.width(32);
        image.height(24);
        image.format("jpeg");
        image.data(jpeg_of(o.bgr));
        obs.side_cam(image);
        obs.wrist_cam(image);
        out.add(obs, t++);
        if (o.step == 4 && o.segment == 0) {
            msg::FailureAlert a;
            a.robot_id("r1");
            a.episode(episode());
            a.step(4);
            a.detector("float");
            a.threshold(0.25);
            a.rewind_step(2);
            out.add(a, t++);
            out.add(event(msg::EVENT_REWIND_DONE, msg::VERDICT_NONE, "r1"), t++);
        }
        if (o.segment == 1 && o.step == 2) out.add(event(msg::EVENT_TAKEOVER_START, msg::VERDICT_NONE, "op1"), t++);
        if (o.step == 0 || (o.segment == 1 && o.step == 2)) continue;  // no embedding for views between steps
        msg::PolicyEmbedding e;
        e.robot_id("r1");
        e.episode(episode());
        e.segment(o.segment);
        e.step(o.step);
        e.human_control(o.mode == 3);
        e.embedding(std::vector<float>{static_cast<float>(o.step), 1.0f, static_cast<float>(o.segment)});
        out.add(e, t++);
    }
    out.add(event(msg::EVENT_VERDICT, msg::VERDICT_SUCCESS, "op1"), t++);
    out.add(event(msg::EVENT_EPISODE_END, msg::VERDICT_NONE, "r1"), t++);
    out.close();
}

// The same episode as the robot node stores it.
void write_store(const std::string& root) {
    auto writer = episode_store::EpisodeWriter::create(
        root, "r1", 0, {{"robot_id", "r1"}, {"task", "pick_place"}, {"policy_version", "v1"}, {"episode", 0}});
    REQUIRE(writer.ok());
    for (std::size_t n = 1; n < observed.size(); ++n) {  // the store keeps step 0's last view only
        const auto& o = observed[n];
        if (o.segment == 1 && o.step == 2) {
            REQUIRE(writer->append_event({{"kind", "alert"}, {"step", 4}, {"detector", "float"}, {"threshold", 0.25}})
                        .ok());
            REQUIRE(writer->append_event({{"kind", "rewind"}, {"from", 4}, {"to", 2}}).ok());
            REQUIRE(writer->append_event({{"kind", "takeover_start"}, {"operator_id", "op1"}, {"step", 2}}).ok());
            continue;
        }
        episode_store::StepRecord s;
        s.step = static_cast<int>(o.step);
        s.segment = o.segment;
        s.source = o.mode == 3 ? episode_store::ControlSource::intervention : episode_store::ControlSource::robot;
        s.pose = {o.x, 0.0, 0.1, 1, 0, 0, 0, 1, 0};
        s.action = {o.displacement, 0.0, 0.0, o.gripper_command};
        if (o.step > 0) s.embedding = {static_cast<float>(o.step), 1.0f, static_cast<float>(o.segment)};
        REQUIRE(writer->append_step(s, jpeg_of(o.bgr), jpeg_of(o.bgr)).ok());
    }
    REQUIRE(writer->finish({{"verdict", "success"}, {"verdict_source", "op1"}, {"policy_only", false}}).ok());
}

nlohmann::json expected_values() {
    auto rgb = [](cv::Vec3b bgr) { return nlohmann::json::array({bgr[2], bgr[1], bgr[0]}); };
    return {{"rows", 5},
            {"episode_ends", {5}},
            {"steps", {0, 1, 2, 3, 4}},
            {"tcp_x", {0.00, 0.01, 0.02, 0.05, 0.07}},
            {"action_x", {0.01, 0.02, 0.05, 0.07, 0.08}},
            {"gripper_command", {0.0, 1.0, 1.0, 0.0, 0.0}},
            {"action_mode", {1, 2, 3, 3, 3}},
            {"hdf5_action_modes", {0, 0, 1, 1, 1}},
            {"intv_labels", {0, -10, 1, 1, 1}},
            {"rewards", {0, 0, 0, 0, 1}},
            {"side_rgb",
             {rgb(observed[1].bgr), rgb(observed[2].bgr), rgb(observed[6].bgr), rgb(observed[7].bgr),
              rgb(observed[8].bgr)}},
            {"tags",
             {{"robot_id", "r1"},
              {"task", "pick_place"},
              {"policy_version", "v1"},
              {"episode", 0},
              {"operators", {"op1"}},
              {"detector", "float"},
              {"verdict", "success"},
              {"rewound_steps", 2}}},
            {"library_steps", {1, 2, 3, 4, 5}},
            {"library_segments", {0, 0, 1, 1, 1}}};
}

void check_with_python(const std::string& expected, const std::string& zarr, const std::string& hdf5,
                       const std::string& library = "") {
    std::vector<std::string> args{ARMADA_SOURCE_DIR "/tests/export/check_export.py", expected, zarr, hdf5};
    if (!library.empty()) args.push_back(library);
    armada::test::Process check("/usr/bin/python3", args);
    const auto code = check.wait(120s);
    INFO(check.stderr_text());
    REQUIRE(code == 0);
}

}  // namespace

TEST_CASE("a recorded episode exports to a zarr ReplayBuffer and robomimic HDF5 that zarr and h5py read as expected") {
    const std::string dir = armada::test::scratch_dir("export-recording");
    write_recording(dir + "/session.mcap");
    std::ofstream(dir + "/expected.json") << expected_values().dump();
    const auto zarr = run_armada({"export", dir + "/session.mcap", "--format", "zarr", "--output", dir + "/out.zarr",
                                  "--pre-intervention-steps", "1", "--json"},
                                 60s);
    INFO(zarr.err);
    REQUIRE(zarr.exit_code == 0);
    const auto summary = nlohmann::json::parse(zarr.out);
    CHECK(summary["episodes"] == 1);
    CHECK(summary["rows"] == 5);
    CHECK(summary["rows_per_mode"]["intervention"] == 3);
    const auto hdf5 = run_armada(
        {"export", dir, "--format", "robomimic", "--output", dir + "/out.hdf5", "--pre-intervention-steps", "1"}, 60s);
    REQUIRE(hdf5.exit_code == 0);
    const auto library = run_armada({"float", "build-library", dir, "--task", "pick_place", "--policy-version", "v1",
                                     "--select", "success", "--output", dir + "/library", "--json"},
                                    60s);
    INFO(library.err);
    REQUIRE(library.exit_code == 0);
    CHECK(nlohmann::json::parse(library.out)["demonstrations"] == 1);
    check_with_python(dir + "/expected.json", dir + "/out.zarr", dir + "/out.hdf5", dir + "/library");

    // The policy alone never finished this episode: no policy-success demonstration.
    const auto none = run_armada({"float", "build-library", dir, "--task", "pick_place", "--policy-version", "v1",
                                  "--output", dir + "/library-policy"},
                                 60s);
    CHECK(none.exit_code == 1);
    CHECK_THAT(none.err, Catch::Contains("no policy-success episode of pick_place v1"));
}

TEST_CASE("the episode store exports the same rows, and a broken episode is left out by name, the rest exported") {
    const std::string dir = armada::test::scratch_dir("export-store");
    write_store(dir + "/store");
    auto broken = episode_store::EpisodeWriter::create(dir + "/store", "r2", 0,
                                                       {{"task", "pick_place"}, {"policy_version", "v1"}});
    REQUIRE(broken.ok());
    const std::string broken_lines = broken->directory() + "/steps.jsonl";
    std::ofstream(broken_lines, std::ios::app) << "{\"kind\": \"step\", \"step\": \"three\"}\n{}\n";
    auto expected = expected_values();
    expected["tags"]["detector"] = "float";
    std::ofstream(dir + "/expected.json") << expected.dump();

    for (const auto& [format, output] : {std::pair{"zarr", "/out.zarr"}, std::pair{"robomimic", "/out.hdf5"}}) {
        const auto run = run_armada({"export", "--from-store", dir + "/store", "--format", format, "--output",
                                     dir + output, "--pre-intervention-steps", "1", "--json"},
                                    60s);
        INFO(run.err);
        REQUIRE(run.exit_code == 0);
        const auto summary = nlohmann::json::parse(run.out);
        CHECK(summary["episodes"] == 1);
        REQUIRE(summary["left_out"].size() == 1);
        CHECK_THAT(summary["left_out"][0].get<std::string>(), Catch::StartsWith(broken_lines + ":2: malformed record"));
    }
    check_with_python(dir + "/expected.json", dir + "/out.zarr", dir + "/out.hdf5");

    // An existing export is not replaced silently; with --overwrite it is, with Sirius weights.
    const auto again = run_armada({"export", "--from-store", dir + "/store", "--output", dir + "/out.zarr"}, 60s);
    CHECK(again.exit_code == 1);
    CHECK_THAT(again.err, Catch::Contains(dir + "/out.zarr: exists (pass --overwrite to replace it)"));
    const auto weighted = run_armada({"export", "--from-store", dir + "/store", "--output", dir + "/out.zarr",
                                      "--overwrite", "--sample-weights", "--pre-intervention-steps", "1"},
                                     60s);
    REQUIRE(weighted.exit_code == 0);
    // 1 robot row, 1 pre-intervention, 3 intervention: weights 1, 0, 1/3 each, scaled to mean 1 over the 4 counted.
    expected["sample_weights"] = {2.0, 0.0, 2.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0};
    std::ofstream(dir + "/expected.json") << expected.dump();
    check_with_python(dir + "/expected.json", dir + "/out.zarr", dir + "/out.hdf5");
}

TEST_CASE("armada export refuses contradictory or missing inputs") {
    const auto both = run_armada({"export", "a.mcap", "--from-store", "/tmp", "--output", "/tmp/x.zarr"}, 30s);
    CHECK(both.exit_code == 2);
    const auto no_store = run_armada({"export", "--from-store", "/nonexistent/store", "--output", "/tmp/x.zarr"}, 30s);
    CHECK(no_store.exit_code == 2);
    CHECK_THAT(no_store.err, Catch::Contains("/nonexistent/store: not an episode store folder"));
    const auto format = run_armada({"export", "a.mcap", "--format", "csv", "--output", "/tmp/x"}, 30s);
    CHECK(format.exit_code == 2);
}

TEST_CASE("a channel recorded with another IDL is skipped with a warning, the others still read") {
    const std::string path = armada::test::scratch_dir("export-other-idl") + "/other.mcap";
    armada::test::RecordingBuilder out(path);
    out.add(event(msg::EVENT_EPISODE_START, msg::VERDICT_NONE, "r1"), 1);
    out.use_schema("module armada { module msg { struct PolicyEmbedding { long step; }; }; };");
    msg::PolicyEmbedding e;
    e.robot_id("r1");
    e.episode(episode());
    e.step(1);
    out.add(e, 2);
    out.close();
    auto read = armada::recording::load({path});
    REQUIRE(read.ok());
    CHECK(read->events.size() == 1);
    CHECK(read->embeddings.empty());
    REQUIRE(read->warnings.size() == 1);
    CHECK_THAT(read->warnings[0], Catch::Contains("was recorded with another IDL of armada::msg::PolicyEmbedding"));
}
