#include "armada/sim/episodes.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "armada/common/input_file.hpp"
#include "armada/zarr/replay_buffer.hpp"

namespace armada::sim {

namespace {

// A failure without an injected cause becomes one where progress stopped for good.
int last_progress_step(const std::vector<double>& work) {
    double best = std::numeric_limits<double>::infinity();
    int step = 0;
    for (std::size_t t = 0; t < work.size(); ++t) {
        if (work[t] < best - 0.005) {
            best = work[t];
            step = static_cast<int>(t) + 1;
        }
    }
    return step;
}

FailureMode mode_named(const nlohmann::json& name) {
    const auto mode = parse_choice(failure_modes, name.get<std::string>());
    if (!mode) {
        throw std::invalid_argument(fmt::format("unknown failure mode {}", name.dump()));
    }
    return *mode;
}

std::vector<float> flatten(const std::vector<std::vector<Action>>& chunks) {
    std::vector<float> row;
    for (const auto& chunk : chunks) {
        for (const auto& a : chunk) {
            row.insert(row.end(), {static_cast<float>(a.delta.x()), static_cast<float>(a.delta.y()),
                                   static_cast<float>(a.delta.z()), static_cast<float>(a.gripper)});
        }
    }
    return row;
}

}  // namespace

int policy_target(const SceneState& state) {
    const int distractor = static_cast<int>(state.objects.size()) - 1;
    const bool wrong = state.planned_failure == FailureMode::wrong_target && state.step >= state.failure_trigger_step;
    return wrong && distractor >= 2 ? distractor : 0;
}

double remaining_work(const SceneState& state) {
    const auto& item = state.objects[0];
    const auto& target = state.objects[1];
    if (state.task == Task::drawer) {
        const double opening = target.position.y() - item.position.y();
        const double to_handle = state.held == 0 ? 0.0 : (state.ee - item.position).norm();
        return std::max(0.0, World::drawer_open - opening) + 0.5 * to_handle;
    }
    const double to_target =
        std::hypot(item.position.x() - target.position.x(), item.position.y() - target.position.y());
    const double to_item = state.held == 0 ? 0.0 : (state.ee - item.position).norm();
    return to_target + 0.5 * to_item;
}

Action policy_action(World& world, ImitationPolicy& policy) {
    const SceneState& state = world.state();
    const int t = state.step;
    const int target = policy_target(state);
    if (target != 0) {
        world.mark_failure(FailureMode::wrong_target);
    }
    if (state.planned_failure == FailureMode::stall && t >= state.failure_trigger_step) {
        // Freezes, twitching back and forth: it never gets anywhere again.
        Action twitch;
        twitch.delta = Vec3((t % 2 == 0 ? 1.0 : -1.0) * 0.004, 0.0, 0.0);
        twitch.gripper = state.gripper >= 0.5 ? 1.0 : 0.0;
        world.mark_failure(FailureMode::stall);
        return twitch;
    }
    return policy.act(state, target);
}

bool policy_would_succeed(World world, const ImitationPolicy& policy, int steps_left) {
    const auto alone = policy.clone();
    for (int t = 0; t < steps_left && !world.success(); ++t) {
        world.step(policy_action(world, *alone));
    }
    return world.success();
}

int default_max_steps(Task /*task*/) {
    return 160;
}  // both tasks: ~2.5x the slowest demonstration

EpisodeRecord run_expert_episode(Task task, std::uint32_t seed, const Encoder& encoder, int max_steps, Engine engine) {
    EpisodeRecord record;
    record.engine = engine;
    record.task = task;
    record.seed = seed;
    record.expert = true;
    World world(task, seed, {}, engine);
    std::mt19937 style_rng(seed ^ 0x51ed270bU);
    ScriptedExpert expert(random_style(style_rng), seed);
    // DART-style noise: the executed action is perturbed, the recorded one is the
    // expert's, so demonstrations show how to correct small misalignments.
    std::normal_distribution<double> noise(0.0, 0.004);
    for (int t = 0; t < max_steps && !world.success(); ++t) {
        const auto features = policy_features(world.state());
        const Action action = expert.act(world.state());
        Action executed = action;
        executed.delta += Vec3(noise(style_rng), noise(style_rng), 0.5 * noise(style_rng));
        world.step(executed);
        record.actions.push_back(executed);
        record.demonstration.push_back({features, action});
        record.embeddings.push_back(encoder.encode(render(world.state()), world.state()));
    }
    record.success = world.success();
    if (!record.success) {
        record.failure_step = std::max(0, world.state().failure_step);
        record.failure = world.state().failure;
    }
    return record;
}

EpisodeRecord run_policy_episode(Task task, std::uint32_t seed, ImitationPolicy& policy, const FailureOptions& failures,
                                 const Encoder& encoder, int max_steps, const ActionSampling& sampling, Engine engine) {
    EpisodeRecord record;
    record.engine = engine;
    record.task = task;
    record.seed = seed;
    record.failures = failures;
    record.sampling = sampling;
    record.sampling.every = policy.chunk();
    World world(task, seed, failures, engine);
    policy.reset();
    std::mt19937 sampler(seed ^ 0x5bac5bacU);
    std::vector<double> work;
    for (int t = 0; t < max_steps && !world.success(); ++t) {
        if (sampling.count > 0 && t % policy.chunk() == 0) {
            record.action_samples.push_back(flatten(policy.sample_chunks(world.state(), policy_target(world.state()),
                                                                         sampling.count, sampling.horizon, sampler)));
        }
        const Action action = policy_action(world, policy);
        world.step(action);
        record.actions.push_back(action);
        const CameraImages images = render(world.state());
        auto latent = policy.embed(images, world.state());
        if (latent) {
            record.embeddings.push_back(std::move(*latent));
            record.encoder_embeddings.push_back(encoder.encode(images, world.state()));
        } else {
            record.embeddings.push_back(encoder.encode(images, world.state()));
        }
        work.push_back(remaining_work(world.state()));
    }
    record.success = world.success();
    if (!record.success) {
        record.failure = world.state().failure;
        record.failure_step = world.state().failure_step >= 0 ? world.state().failure_step : last_progress_step(work);
    }
    return record;
}

std::vector<SceneState> replay(const EpisodeRecord& record) {
    World world(record.task, record.seed, record.expert ? FailureOptions{} : record.failures, record.engine);
    std::vector<SceneState> states{world.snapshot()};
    for (const auto& action : record.actions) {
        world.step(action);
        states.push_back(world.snapshot());
    }
    return states;
}

nlohmann::json failure_json(const FailureOptions& f) {
    nlohmann::json out{{"distractors", f.distractors}, {"force", failure_mode_name(f.force)}};
    for (const auto& r : failure_rates) {
        out[std::string(r.key)] = f.*r.rate;
    }
    return out;
}

FailureOptions failure_options(const nlohmann::json& in) {
    FailureOptions f;
    for (const auto& r : failure_rates) {
        const std::string key(r.key);
        f.*r.rate = r.may_be_absent && !in.contains(key) ? 0.0 : in.at(key).get<double>();
    }
    f.distractors = in.at("distractors").get<int>();
    f.force = mode_named(in.at("force"));
    return f;
}

Result<void> write_episode(const EpisodeRecord& record, const std::string& json_path) {
    nlohmann::json out{{"engine", engine_name(record.engine)},
                       {"task", task_name(record.task)},
                       {"seed", record.seed},
                       {"expert", record.expert},
                       {"steps", record.steps()},
                       {"success", record.success},
                       {"failure_step", record.success ? nlohmann::json(nullptr) : nlohmann::json(record.failure_step)},
                       {"failure_mode", failure_mode_name(record.failure)}};
    out["failures"] = failure_json(record.failures);
    nlohmann::json actions = nlohmann::json::array();
    for (const auto& a : record.actions) {
        actions.push_back({a.delta.x(), a.delta.y(), a.delta.z(), a.gripper});
    }
    out["actions"] = actions;
    if (record.sampling.count > 0) {
        out["action_samples"] = {
            {"count", record.sampling.count}, {"horizon", record.sampling.horizon}, {"every", record.sampling.every}};
    }
    if (record.expert) {
        nlohmann::json features = nlohmann::json::array();
        nlohmann::json intended = nlohmann::json::array();
        for (const auto& step : record.demonstration) {
            features.push_back(step.features);
            const auto& a = step.action;
            intended.push_back({a.delta.x(), a.delta.y(), a.delta.z(), a.gripper});
        }
        out["features"] = features;
        out["expert_actions"] = intended;  // what the expert meant; "actions" is what ran
        if (std::any_of(record.demonstration.begin(), record.demonstration.end(),
                        [](const DemoStep& step) { return step.weight != 1.0; })) {
            nlohmann::json weights = nlohmann::json::array();
            for (const auto& step : record.demonstration) weights.push_back(step.weight);
            out["weights"] = weights;
        }
    }
    std::ofstream file(json_path, std::ios::trunc);
    file << out.dump() << '\n';
    if (!file) {
        return Error{fmt::format("{}: cannot write the episode (disk full or not writable)", json_path)};
    }
    return success();
}

Result<EpisodeRecord> read_episode(const std::string& json_path) {
    constexpr std::uintmax_t max_episode_bytes = std::uintmax_t{1} << 30;
    if (auto size = input_file_size(json_path, max_episode_bytes); !size) {
        return Error{fmt::format("{}: {}", json_path, size.error().message)};
    }
    std::ifstream file(json_path);
    if (!file) {
        return Error{fmt::format("{}: cannot read the episode", json_path)};
    }
    const auto in = nlohmann::json::parse(file, nullptr, false);
    if (in.is_discarded() || !in.is_object()) {
        return Error{fmt::format("{}: not an episode (invalid JSON)", json_path)};
    }
    try {
        EpisodeRecord record;
        record.source = json_path;
        auto task = parse_task(in.at("task").get<std::string>());
        if (!task) {
            return Error{fmt::format("{}: {}", json_path, task.error().message)};
        }
        record.task = task.value();
        // Episodes written before the MuJoCo engine carry no "engine": planar.
        record.engine = Engine::planar;
        if (in.contains("engine")) {
            auto engine = parse_engine(in.at("engine").get<std::string>());
            if (!engine) {
                return Error{fmt::format("{}: \"engine\": {}", json_path, engine.error().message)};
            }
            record.engine = engine.value();
        }
        record.seed = in.at("seed").get<std::uint32_t>();
        record.expert = in.at("expert").get<bool>();
        record.success = in.at("success").get<bool>();
        record.failure_step = in.at("failure_step").is_null() ? -1 : in.at("failure_step").get<int>();
        record.failure = mode_named(in.at("failure_mode"));
        record.failures = failure_options(in.at("failures"));
        const auto to_action = [](const nlohmann::json& a) {
            return Action{Vec3(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>()),
                          a.at(3).get<double>()};
        };
        if (in.contains("action_samples")) {
            record.sampling.count = in["action_samples"].at("count").get<int>();
            record.sampling.horizon = in["action_samples"].at("horizon").get<int>();
            record.sampling.every = in["action_samples"].value("every", NearestNeighbourPolicy::chunk_steps);
        }
        const auto& actions = in.at("actions");
        const bool weighted = in.contains("weights");
        for (std::size_t t = 0; t < actions.size(); ++t) {
            record.actions.push_back(to_action(actions[t]));
            if (record.expert) {
                record.demonstration.push_back({in.at("features").at(t).get<std::vector<double>>(),
                                                to_action(in.at("expert_actions").at(t)),
                                                weighted ? in["weights"].at(t).get<double>() : 1.0});
            }
        }
        return record;
    } catch (const nlohmann::json::exception& error) {
        return Error{fmt::format("{}: malformed episode: {}", json_path, error.what())};
    } catch (const std::invalid_argument& error) {
        return Error{fmt::format("{}: malformed episode: {}", json_path, error.what())};
    }
}

Result<std::vector<EpisodeRecord>> read_episodes(const std::string& folder) {
    std::error_code error;
    if (!std::filesystem::is_directory(folder, error)) {
        return Error{fmt::format("{}: no such folder", folder)};
    }
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
        const auto name = entry.path().filename().string();
        if (name.rfind("episode_", 0) == 0 && entry.path().extension() == ".json") {
            files.push_back(entry.path());
        }
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) {
        return Error{fmt::format("{}: no episode_*.json files", folder)};
    }
    std::vector<EpisodeRecord> records;
    for (const auto& file : files) {
        auto record = read_episode(file.string());
        if (!record) {
            return record.error();
        }
        records.push_back(std::move(record).value());
    }
    return records;
}

Result<DemonstrationSet> read_demonstrations(const std::string& folder, std::optional<Task> task) {
    const std::string episodes = folder + "/episodes";
    std::error_code error;
    if (!std::filesystem::is_directory(episodes, error)) {
        return Error{
            fmt::format("{} has no episodes/ folder (make one with `armada sim demos --output {}`)", folder, folder)};
    }
    auto records = read_episodes(episodes);
    if (!records) {
        return records.error();
    }
    DemonstrationSet set;
    set.task = task.value_or(records->front().task);
    set.engine = records->front().engine;
    for (auto& record : records.value()) {
        if (record.task != set.task) {
            return Error{
                fmt::format("{} holds {} episodes, not only {}", folder, task_name(record.task), task_name(set.task))};
        }
        if (record.engine != set.engine) {
            return Error{fmt::format("{} holds episodes of both engines ({} and {})", folder, engine_name(set.engine),
                                     engine_name(record.engine))};
        }
        if (record.expert && record.success) {
            set.samples += record.steps();
            set.longest = std::max(set.longest, record.steps());
            set.demonstrations.push_back(std::move(record.demonstration));
        }
    }
    if (set.demonstrations.empty()) {
        return Error{fmt::format("{} holds no successful demonstration", episodes)};
    }
    return set;
}

std::string outcome_name(const EpisodeRecord& record) {
    if (record.success) return "success";
    return record.failure == FailureMode::none ? "policy" : failure_mode_name(record.failure);
}

cv::Mat contact_sheet(const EpisodeRecord& record, int columns) {
    const auto states = replay(record);
    const int frames = std::min<int>(columns * 2, static_cast<int>(states.size()));
    const int size = 96;
    const int rows = (frames + columns - 1) / columns;
    cv::Mat sheet(rows * (2 * size + 14), columns * size, CV_8UC3, cv::Scalar(30, 30, 30));
    for (int k = 0; k < frames; ++k) {
        const std::size_t index =
            frames == 1 ? 0 : static_cast<std::size_t>(k) * (states.size() - 1) / static_cast<std::size_t>(frames - 1);
        const auto images = render(states[index], size, size);
        const int x = (k % columns) * size;
        const int y = (k / columns) * (2 * size + 14);
        images.side.copyTo(sheet(cv::Rect(x, y, size, size)));
        images.wrist.copyTo(sheet(cv::Rect(x, y + size, size, size)));
        cv::putText(sheet, fmt::format("t={}", index), {x + 2, y + 2 * size + 11}, cv::FONT_HERSHEY_PLAIN, 0.8,
                    cv::Scalar(230, 230, 230), 1);
    }
    return sheet;
}

Result<int> write_demonstrations_zarr(const std::vector<EpisodeRecord>& records, const std::string& path,
                                      int camera_width, int camera_height) {
    std::error_code ec;
    if (std::filesystem::exists(path, ec)) {
        // Replaces an earlier ReplayBuffer, never anything else that happens to be there.
        if (!std::filesystem::exists(std::filesystem::path(path) / ".zgroup", ec)) {
            return Error{fmt::format("{}: exists and is not a zarr group; not replacing it", path)};
        }
        std::filesystem::remove_all(path, ec);
        if (ec) return Error{fmt::format("{}: cannot replace: {}", path, ec.message())};
    }
    auto writer = zarr::ReplayBufferWriter::create(
        path, {{"producer", "armada sim demos"}, {"layout", "diffusion_policy.ReplayBuffer"}}, {});
    if (!writer) return writer.error();
    int episodes = 0;
    for (const auto& record : records) {
        if (!record.expert || !record.success || record.demonstration.size() != record.actions.size()) continue;
        const auto states = replay(record);
        for (std::size_t t = 0; t < record.actions.size(); ++t) {
            const SceneState& s = states[t];
            const auto images = render(s, camera_width, camera_height);
            cv::Mat side, wrist;
            cv::cvtColor(images.side, side, cv::COLOR_BGR2RGB);
            cv::cvtColor(images.wrist, wrist, cv::COLOR_BGR2RGB);
            zarr::ReplayRow row;
            row.side = side.data;
            row.wrist = wrist.data;
            const auto rot6d = rot6d_from_yaw(s.ee_yaw);
            row.tcp_pose = {s.ee.x(), s.ee.y(), s.ee.z(), rot6d[0], rot6d[1], rot6d[2], rot6d[3], rot6d[4], rot6d[5]};
            row.gripper = s.gripper;
            const Action& intended = record.demonstration[t].action;
            const Vec3 target = s.ee + intended.delta;
            row.action = {target.x(), target.y(), target.z(), rot6d[0], rot6d[1],
                          rot6d[2],   rot6d[3],   rot6d[4],   rot6d[5], intended.gripper};
            row.action_mode = 0;  // HUMAN: a demonstration
            row.timestamp = static_cast<double>(t) * World::dt;
            row.step = static_cast<std::int64_t>(t);
            if (auto appended = writer->append(row, camera_height, camera_width); !appended) return appended.error();
        }
        writer->end_episode({{"task", task_name(record.task)},
                             {"engine", engine_name(record.engine)},
                             {"seed", record.seed},
                             {"verdict", "success"},
                             {"rows", record.actions.size()},
                             {"source", record.source}});
        ++episodes;
    }
    if (auto finished = writer->finish(); !finished) return finished.error();
    return episodes;
}

}  // namespace armada::sim
