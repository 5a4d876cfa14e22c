#include "armada/experiment/post_training.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>

#include "armada/robot/episode_store.hpp"
#include "armada/sim/episodes.hpp"

namespace armada::experiment {

namespace fs = std::filesystem;

namespace {

bool human(robot::ControlSource s) {
    return s == robot::ControlSource::human || s == robot::ControlSource::intervention;
}

// The stored episode as demonstrations (one per contiguous run of kept
// steps); none when it cannot give any.
std::vector<sim::EpisodeRecord> as_demonstrations(const robot::EpisodeLog& log, const PostTrainingOptions& o, sim::Task task,
                                                  int& human_samples) {
    if (!log.summary || log.summary->value("verdict", "") != "success" || log.header.value("task", "") != o.task ||
        !log.start || log.start->scene_features.empty() || log.steps.empty()) {
        return {};
    }
    const bool helped = std::any_of(log.steps.begin(), log.steps.end(), [](const auto& s) { return human(s.source); });
    std::vector<sim::EpisodeRecord> records;
    bool open = false;
    const std::vector<double>* before = &log.start->scene_features;
    for (std::size_t i = 0; i < log.steps.size(); ++i) {
        const auto& step = log.steps[i];
        if (step.scene_features.size() != before->size()) return {};
        const bool keep = human(step.source) || !helped || o.robot_steps == RobotSteps::all;
        if (!keep) {
            open = false;
            before = &step.scene_features;
            continue;
        }
        if (!open) {
            records.emplace_back();
            records.back().task = task;
            records.back().expert = true;
            records.back().success = true;
            open = true;
        }
        sim::EpisodeRecord& record = records.back();
        double weight = 1.0;
        if (o.reweighting == Reweighting::sirius) {
            if (human(step.source)) {
                weight = o.intervention_weight;
            } else {
                // A robot step shortly before a human one led to the takeover.
                for (std::size_t k = i + 1; k < log.steps.size() && k <= i + static_cast<std::size_t>(o.pre_intervention_steps); ++k) {
                    if (human(log.steps[k].source)) {
                        weight = 0.0;
                        break;
                    }
                }
            }
        }
        human_samples += human(step.source) ? 1 : 0;
        const sim::Action action{sim::Vec3(step.action[0], step.action[1], step.action[2]), step.action[3]};
        record.actions.push_back(action);
        record.demonstration.push_back({*before, action, weight});
        before = &step.scene_features;
    }
    return records;
}

}  // namespace

Result<PostTrainingResult> post_train(const std::string& policy, const std::string& store, const std::string& output,
                                      const PostTrainingOptions& o) {
    auto task = sim::parse_task(o.task);
    if (!task) return task.error();
    std::error_code ec;
    const fs::path target = fs::path(output) / "episodes";
    fs::create_directories(target, ec);
    if (ec) return Error{fmt::format("{}: cannot create: {}", target.string(), ec.message())};
    for (const auto& entry : fs::directory_iterator(fs::path(policy) / "episodes", ec)) {
        if (entry.path().extension() != ".json") continue;
        fs::copy_file(entry.path(), target / entry.path().filename(), fs::copy_options::overwrite_existing, ec);
        if (ec) return Error{fmt::format("{}: cannot copy to {}: {}", entry.path().string(), target.string(), ec.message())};
    }
    if (ec) return Error{fmt::format("{}/episodes: {}", policy, ec.message())};
    auto episodes = robot::list_store_episodes(store);
    if (!episodes) return episodes.error();
    PostTrainingResult result;
    for (const auto& directory : episodes.value()) {
        auto log = robot::read_episode(directory);
        if (!log) {
            spdlog::warn("post-training leaves out {}", log.error().message);
            ++result.episodes_skipped;
            continue;
        }
        int human_samples = 0;
        const auto records = as_demonstrations(log.value(), o, *task, human_samples);
        if (records.empty()) {
            ++result.episodes_skipped;
            continue;
        }
        for (std::size_t k = 0; k < records.size(); ++k) {
            const std::string name = fmt::format("episode_{}_{}_{}{}.json", o.label, fs::path(directory).parent_path().filename().string(),
                                                 fs::path(directory).filename().string(), k == 0 ? "" : fmt::format("_{}", k));
            if (auto written = sim::write_episode(records[k], (target / name).string()); !written) return written.error();
            result.samples_added += records[k].steps();
        }
        ++result.episodes_added;
        result.human_samples += human_samples;
    }
    return result;
}

}  // namespace armada::experiment
