// Post-training reads the robots' episode store: successful episodes of the
// task become demonstrations pairing the scene before a step with the step's
// action — by default the human's corrections and the episodes the policy
// finished alone; with every step, Sirius reweighting weighs human steps up
// and the robot steps just before a takeover to zero. The rest is left out.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "armada/episode_store/episode_store.hpp"
#include "armada/experiment/post_training.hpp"
#include "armada/exporter/dataset.hpp"
#include "armada/exporter/writers.hpp"
#include "armada/policy/training.hpp"
#include "armada/sim/episodes.hpp"
#include "armada/zarr/replay_buffer.hpp"
#include "process.hpp"

namespace episode_store = armada::episode_store;

namespace {

namespace experiment = armada::experiment;

// Scene features after step t: (t, t, ...), so pairs are easy to check.
std::vector<double> features(int t) {
    return std::vector<double>(10, static_cast<double>(t));
}

std::vector<std::uint8_t> jpeg(int shade) {
    std::vector<std::uint8_t> bytes;
    cv::imencode(".jpg", cv::Mat(24, 24, CV_8UC3, cv::Scalar(shade, 128, 255 - shade)), bytes);
    return bytes;
}

// An episode of `steps` steps; from `human_from` on a human drives.
void store_episode(const std::string& root, const std::string& robot_id, std::uint32_t n, int steps, int human_from,
                   const std::string& verdict, bool with_features = true, const std::string& task = "push",
                   bool with_images = false) {
    auto writer = episode_store::EpisodeWriter::create(root, robot_id, n,
                                                       {{"robot_id", robot_id}, {"task", task}, {"episode", n}});
    REQUIRE(writer.ok());
    for (int t = 0; t <= steps; ++t) {
        episode_store::StepRecord s;
        s.step = t;
        s.source = t >= human_from ? episode_store::ControlSource::intervention : episode_store::ControlSource::robot;
        s.action = {0.001 * t, 0.0, -0.001 * t, t % 2 == 0 ? 1.0 : 0.0};
        if (with_features) s.scene_features = features(t);
        if (t > 0) s.embedding = {1.0F};
        s.pose = {0.01 * t, 0.0, 0.1, 1, 0, 0, 0, -1, 0};
        const auto image = with_images ? jpeg(t * 4) : std::vector<std::uint8_t>{};
        REQUIRE(writer->append_step(s, image, image).ok());
    }
    REQUIRE(writer->finish({{"verdict", verdict}}).ok());
}

nlohmann::json read_json(const std::string& path) {
    std::ifstream file(path);
    REQUIRE(file.good());
    return nlohmann::json::parse(file);
}

}  // namespace

TEST_CASE("post-training turns successful stored episodes into weighted demonstrations") {
    const std::string dir = armada::test::scratch_dir("post-training");
    // The policy so far: one demonstration of its own.
    const armada::sim::Encoder encoder;
    const auto demo = armada::sim::run_expert_episode(armada::sim::Task::push, 3, encoder, 160);
    std::filesystem::create_directories(dir + "/policy/episodes");
    REQUIRE(armada::sim::write_episode(demo, dir + "/policy/episodes/episode_0000.json").ok());

    store_episode(dir + "/store", "r1", 0, 30, 20, "success");                      // robot 1..19, human 20..30
    store_episode(dir + "/store", "r1", 1, 10, 99, "missed_failure");               // left out: not a success
    store_episode(dir + "/store", "r2", 0, 10, 99, "success", false);               // left out: no scene features
    store_episode(dir + "/store", "r2", 1, 10, 99, "success", true, "pick_place");  // left out: another task
    store_episode(dir + "/store", "r3", 0, 12, 99, "success");                      // the policy alone

    experiment::PostTrainingOptions options;
    options.task = "push";
    options.reweighting = experiment::Reweighting::sirius;
    options.robot_steps = experiment::RobotSteps::all;
    options.intervention_weight = 2.0;
    options.pre_intervention_steps = 5;
    options.label = "r1";
    auto result = experiment::post_train(dir + "/policy", dir + "/store", dir + "/next", options);
    REQUIRE(result.ok());
    CHECK(result->episodes_added == 2);
    CHECK(result->episodes_skipped == 3);
    CHECK(result->samples_added == 30 + 12);
    CHECK(result->human_samples == 11);

    CHECK(std::filesystem::exists(dir + "/next/episodes/episode_0000.json"));
    const auto added = read_json(dir + "/next/episodes/episode_r1_r1_episode_000000.json");
    REQUIRE(added["features"].size() == 30);
    for (int t = 1; t <= 30; ++t) {
        INFO("step " << t);
        const auto i = static_cast<std::size_t>(t - 1);
        CHECK(added["features"][i] == nlohmann::json(features(t - 1)));  // the scene before the step
        CHECK(added["expert_actions"][i][0].get<double>() == Approx(0.001 * t));
        CHECK(added["expert_actions"][i][3].get<double>() == (t % 2 == 0 ? 1.0 : 0.0));
        const double weight = t >= 20 ? 2.0 : (t >= 15 ? 0.0 : 1.0);
        CHECK(added["weights"][i].get<double>() == weight);
    }
    // The new policy folder is what a robot loads: every demonstration reads back.
    auto records = armada::sim::read_episodes(dir + "/next/episodes");
    REQUIRE(records.ok());
    CHECK(records->size() == 3);
    CHECK(records->at(1).demonstration[16].weight == 0.0);

    // ARMADA's default: the correction and the autonomous success, uniform weights.
    options.reweighting = experiment::Reweighting::none;
    options.robot_steps = experiment::RobotSteps::autonomous;
    auto plain = experiment::post_train(dir + "/policy", dir + "/store", dir + "/plain", options);
    REQUIRE(plain.ok());
    CHECK(plain->samples_added == 11 + 12);
    const auto correction = read_json(dir + "/plain/episodes/episode_r1_r1_episode_000000.json");
    CHECK_FALSE(correction.contains("weights"));
    REQUIRE(correction["features"].size() == 11);
    CHECK(correction["features"][0] == nlohmann::json(features(19)));  // where the human took over
    CHECK(correction["expert_actions"][0][0].get<double>() == Approx(0.020));
    CHECK(read_json(dir + "/plain/episodes/episode_r1_r3_episode_000000.json")["features"].size() == 12);

    // A store that is not there is named.
    CHECK_THAT(experiment::post_train(dir + "/policy", dir + "/nowhere", dir + "/x", options).error().message,
               Catch::Contains(dir + "/nowhere"));
}

TEST_CASE(
    "fine-tuning a learned policy trains its weights on its data plus the round's kept rows, and records the lineage") {
    namespace policy = armada::policy;
    const std::string dir = armada::test::scratch_dir("fine-tuning");
    // The parent: a tiny policy trained (one epoch) on a buffer of 24 x 24 images.
    store_episode(dir + "/initial", "r0", 0, 20, 99, "success", false, "push", true);
    auto initial = armada::exporter::from_store(dir + "/initial", {});
    REQUIRE(initial.ok());
    armada::exporter::ExportOptions export_options;
    REQUIRE(armada::exporter::write_replay_buffer(dir + "/parent.zarr", initial->episodes, export_options).ok());
    auto parent_data = armada::zarr::read_replay_buffer(dir + "/parent.zarr");
    REQUIRE(parent_data.ok());
    REQUIRE(parent_data->rows == 20);
    policy::PolicyShape shape{16, 8, 16, 8, 32, 2};
    auto parent = policy::VisuomotorPolicy::create(shape, policy::normalisation_of(*parent_data), 1);
    REQUIRE(parent.ok());
    parent->set_metadata({{"version", "v1"}});
    REQUIRE(parent->save(dir + "/v1.pt").ok());

    store_episode(dir + "/store", "r1", 0, 30, 20, "success", true, "push", true);  // robot rows 0..18, human 19..29
    store_episode(dir + "/store", "r1", 1, 10, 99, "failure", true, "push", true);  // left out: not a success
    store_episode(dir + "/store", "r3", 0, 12, 99, "success", true, "push", true);  // the policy alone
    experiment::PostTrainingOptions options;
    options.task = "push";
    experiment::FineTuneOptions tuning;
    tuning.parent_data = {dir + "/parent.zarr"};
    tuning.version = "v2";
    tuning.epochs = 1;
    auto tuned = experiment::fine_tune(dir + "/v1.pt", dir + "/store", dir + "/v2", options, tuning);
    INFO((tuned.ok() ? std::string() : tuned.error().message));
    REQUIRE(tuned.ok());
    // ARMADA: the human's correction and the policy's own success; its steps of the helped episode are left out.
    CHECK(tuned->added.episodes_added == 2);
    CHECK(tuned->added.samples_added == 11 + 12);
    CHECK(tuned->added.human_samples == 11);
    CHECK(tuned->data == std::vector<std::string>{dir + "/parent.zarr", dir + "/v2/round.zarr"});
    auto round = armada::zarr::read_replay_buffer(dir + "/v2/round.zarr");
    REQUIRE(round.ok());
    CHECK(round->episode_ends == std::vector<std::int64_t>{11, 23});
    CHECK(std::count(round->action_mode.begin(), round->action_mode.begin() + 11, 3) == 11);  // intervention rows only
    CHECK(round->sample_weight.empty());

    auto child = policy::VisuomotorPolicy::load(tuned->policy_file);
    REQUIRE(child.ok());
    const auto& m = child->metadata();
    CHECK(m["version"] == "v2");
    CHECK(m["lineage"]["parent"] == dir + "/v1.pt");
    CHECK(m["lineage"]["parent_version"] == "v1");
    CHECK(m["training"]["rows"] == 20 + 23);
    CHECK(m["trained_on"] == nlohmann::json(tuned->data));
    // Real training: the weights moved.
    auto observation = [&] {
        policy::Observation o;
        o.side = cv::Mat(24, 24, CV_8UC3, cv::Scalar(40, 128, 200));
        o.wrist = o.side;
        return o;
    }();
    auto before = parent->encode(observation);
    auto after = child->encode(observation);
    REQUIRE(before.ok());
    REQUIRE(after.ok());
    CHECK(before.value() != after.value());

    // Sirius: every row of the successes, the ones before the takeover weighed 0.
    options.reweighting = experiment::Reweighting::sirius;
    options.pre_intervention_steps = 5;
    auto sirius = experiment::fine_tune(dir + "/v1.pt", dir + "/store", dir + "/v2-sirius", options, tuning);
    REQUIRE(sirius.ok());
    CHECK(sirius->added.samples_added == 30 + 12);
    auto weighted = armada::zarr::read_replay_buffer(dir + "/v2-sirius/round.zarr");
    REQUIRE(weighted.ok());
    REQUIRE(weighted->sample_weight.size() == 42);
    CHECK(std::count(weighted->sample_weight.begin(), weighted->sample_weight.end(), 0.0F) == 5);

    // Nothing to add: the parent's weights under the new version, said so.
    auto empty = experiment::fine_tune(dir + "/v1.pt", dir + "/initial-none", dir + "/v2-none", options, tuning);
    REQUIRE_FALSE(empty.ok());  // a store that is not there is an error
    std::filesystem::create_directories(dir + "/empty-store");
    auto unchanged = experiment::fine_tune(dir + "/v1.pt", dir + "/empty-store", dir + "/v2-none", options, tuning);
    REQUIRE(unchanged.ok());
    CHECK(unchanged->added.samples_added == 0);
    auto same = policy::VisuomotorPolicy::load(unchanged->policy_file);
    REQUIRE(same.ok());
    CHECK(same->metadata()["version"] == "v2");
    CHECK(same->metadata()["lineage"]["note"] == "no new data: the parent's weights");
    CHECK(same->encode(observation).value() == before.value());
}
