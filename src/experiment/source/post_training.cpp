#include "armada/experiment/post_training.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>

#include "armada/episode_store/episode_store.hpp"
#include "armada/exporter/dataset.hpp"
#include "armada/exporter/writers.hpp"
#include "armada/policy/training.hpp"
#include "armada/sim/episodes.hpp"

namespace armada::experiment {

namespace fs = std::filesystem;

namespace {

bool human(episode_store::ControlSource s) {
    return s == episode_store::ControlSource::human || s == episode_store::ControlSource::intervention;
}

// The stored episode as demonstrations (one per contiguous run of kept
// steps); none when it cannot give any.
std::vector<sim::EpisodeRecord> as_demonstrations(const episode_store::EpisodeLog& log, const PostTrainingOptions& o,
                                                  sim::Task task, int& human_samples) {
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
                for (std::size_t k = i + 1;
                     k < log.steps.size() && k <= i + static_cast<std::size_t>(o.pre_intervention_steps); ++k) {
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

bool human_row(const exporter::DatasetRow& row) {
    return row.mode == exporter::ActionMode::human || row.mode == exporter::ActionMode::intervention;
}

// The rows of one successful episode the round keeps, as episodes: all of
// them, or (the policy's steps of a helped episode left out) each contiguous
// human segment.
std::vector<exporter::DatasetEpisode> kept_rows(exporter::DatasetEpisode episode, const PostTrainingOptions& o) {
    const bool helped = std::any_of(episode.rows.begin(), episode.rows.end(), human_row);
    if (!helped || o.robot_steps == RobotSteps::all || o.reweighting == Reweighting::sirius)
        return {std::move(episode)};
    std::vector<exporter::DatasetEpisode> segments;
    std::vector<exporter::DatasetRow> rows = std::move(episode.rows);
    episode.rows.clear();
    for (auto& row : rows) {
        if (!human_row(row)) {
            if (!episode.rows.empty()) segments.push_back(episode);
            episode.rows.clear();
            continue;
        }
        episode.rows.push_back(std::move(row));
    }
    if (!episode.rows.empty()) segments.push_back(std::move(episode));
    return segments;
}

}  // namespace

Result<FineTuneResult> fine_tune(const std::string& parent, const std::string& store, const std::string& output,
                                 const PostTrainingOptions& o, const FineTuneOptions& f) {
    auto model = policy::VisuomotorPolicy::load(parent);
    if (!model) return model.error();
    exporter::Selection selection;
    selection.tasks = {o.task};
    selection.successful_only = true;
    selection.pre_intervention_steps = o.pre_intervention_steps;
    auto collected = exporter::from_store(store, selection);
    if (!collected) return collected.error();
    FineTuneResult result;
    result.added.episodes_skipped = static_cast<int>(collected->skipped.size());
    std::vector<exporter::DatasetEpisode> kept;
    for (auto& episode : collected->episodes) {
        const auto segments = kept_rows(std::move(episode), o);
        result.added.episodes_added += segments.empty() ? 0 : 1;
        for (const auto& segment : segments) {
            result.added.samples_added += static_cast<int>(segment.rows.size());
            result.added.human_samples +=
                static_cast<int>(std::count_if(segment.rows.begin(), segment.rows.end(), human_row));
            kept.push_back(segment);
        }
    }
    std::error_code ec;
    fs::create_directories(output, ec);
    if (ec) return Error{fmt::format("{}: cannot create: {}", output, ec.message())};
    result.policy_file = (fs::path(output) / "policy.pt").string();
    result.data = f.parent_data;
    nlohmann::json lineage{{"parent", parent}, {"parent_version", model->metadata().value("version", "")}};
    policy::VisuomotorPolicy child = model->clone();
    if (kept.empty()) {
        nlohmann::json metadata = model->metadata();
        metadata["version"] = f.version;
        metadata["lineage"] = lineage;
        metadata["lineage"]["note"] = "no new data: the parent's weights";
        child.set_metadata(metadata);
    } else {
        const std::string round = (fs::path(output) / "round.zarr").string();
        exporter::ExportOptions export_options;
        export_options.overwrite = true;
        export_options.sample_weights = o.reweighting == Reweighting::sirius;
        if (auto written = exporter::write_replay_buffer(round, kept, export_options); !written) return written.error();
        result.data.push_back(round);
        zarr::ReplayBuffer data;
        for (const auto& path : result.data) {
            auto buffer = zarr::read_replay_buffer(path);
            if (!buffer) return buffer.error();
            if (auto joined = zarr::append_buffer(data, std::move(buffer).value()); !joined) {
                return Error{fmt::format("{}: {}", path, joined.error().message)};
            }
        }
        policy::TrainingOptions training;
        training.epochs = f.epochs;
        training.learning_rate = f.learning_rate;
        training.seed = f.seed;
        auto report = policy::train(child, data, training);
        if (!report) return report.error();
        result.seconds = report->seconds;
        child.set_metadata(policy::training_metadata(o.task, f.version, result.data, data, *report, training, lineage));
    }
    if (auto saved = child.save(result.policy_file); !saved) return saved.error();
    return result;
}

Result<PostTrainingResult> post_train(const std::string& policy, const std::string& store, const std::string& output,
                                      const PostTrainingOptions& o) {
    auto task = sim::parse_task(o.task);
    if (!task) return task.error();
    // The fleet's episodes join demonstrations of the world they ran in.
    auto parent = sim::read_demonstrations(policy, *task);
    if (!parent) return parent.error();
    std::error_code ec;
    const fs::path target = fs::path(output) / "episodes";
    fs::create_directories(target, ec);
    if (ec) return Error{fmt::format("{}: cannot create: {}", target.string(), ec.message())};
    for (const auto& entry : fs::directory_iterator(fs::path(policy) / "episodes", ec)) {
        if (entry.path().extension() != ".json") continue;
        fs::copy_file(entry.path(), target / entry.path().filename(), fs::copy_options::overwrite_existing, ec);
        if (ec)
            return Error{
                fmt::format("{}: cannot copy to {}: {}", entry.path().string(), target.string(), ec.message())};
    }
    if (ec) return Error{fmt::format("{}/episodes: {}", policy, ec.message())};
    auto episodes = episode_store::list_store_episodes(store);
    if (!episodes) return episodes.error();
    PostTrainingResult result;
    for (const auto& directory : episodes.value()) {
        auto log = episode_store::read_episode(directory);
        if (!log) {
            spdlog::warn("post-training leaves out {}", log.error().message);
            ++result.episodes_skipped;
            continue;
        }
        int human_samples = 0;
        auto records = as_demonstrations(log.value(), o, *task, human_samples);
        for (auto& record : records) record.engine = parent->engine;
        if (records.empty()) {
            ++result.episodes_skipped;
            continue;
        }
        for (std::size_t k = 0; k < records.size(); ++k) {
            const std::string name =
                fmt::format("episode_{}_{}_{}{}.json", o.label, fs::path(directory).parent_path().filename().string(),
                            fs::path(directory).filename().string(), k == 0 ? "" : fmt::format("_{}", k));
            if (auto written = sim::write_episode(records[k], (target / name).string()); !written)
                return written.error();
            result.samples_added += records[k].steps();
        }
        ++result.episodes_added;
        result.human_samples += human_samples;
    }
    return result;
}

}  // namespace armada::experiment
