#include "armada/exporter/expert_library_builder.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>

#include "armada/episode_store/episode_store.hpp"
#include "armada/float_core/npy.hpp"
#include "armada/messages/episodes.hpp"
#include "armada/recording/episode_trace.hpp"

namespace armada::exporter {

namespace fs = std::filesystem;

namespace {

bool wanted(DemoSelection selection, bool success, bool helped, std::size_t human_steps, std::size_t steps) {
    switch (selection) {
        case DemoSelection::policy_success: return success && !helped && human_steps == 0;
        case DemoSelection::success: return success;
        case DemoSelection::human: return steps > 0 && human_steps == steps;
    }
    return false;
}

std::string demo_name(const std::string& robot, std::uint32_t episode) {
    return fmt::format("{}_episode_{:06}", robot, episode);
}

}  // namespace

CollectedDemos demos_from_recording(const recording::Recording& recording, const std::string& task,
                                    const std::string& policy_version, DemoSelection selection) {
    // The embeddings of each (robot, episode, segment, step), to pick the final steps' rows.
    using StepKey = std::tuple<recording::EpisodeId, std::uint32_t, std::uint32_t>;
    std::map<StepKey, const std::vector<float>*> rows;
    for (const auto& s : recording.embeddings) {
        const auto& e = s.msg;
        if (e.episode().task() != task || e.episode().policy_version() != policy_version) continue;
        const recording::EpisodeId id{e.robot_id().to_string(), task, policy_version, e.episode().episode()};
        rows.try_emplace({id, e.segment(), e.step()}, &e.embedding());
    }
    CollectedDemos out;
    const std::string source = recording.files.empty() ? "" : recording.files.front();
    for (const auto& trace : recording::episode_traces(recording)) {
        if (trace.id.task != task || trace.id.policy_version != policy_version) continue;
        if (trace.outcome == recording::Outcome::unfinished || trace.outcome == recording::Outcome::discarded) continue;
        const bool success = trace.verdict == msg::VERDICT_SUCCESS;
        // As the robot's policy_only: a rewind (a false alarm's too) is help.
        const bool rewound = trace.rewound_steps > 0 || std::any_of(trace.steps.begin(), trace.steps.end(),
                                                                    [](const auto& s) { return s.segment > 0; });
        if (!wanted(selection, success, trace.takeovers > 0 || rewound, trace.human_steps(), trace.steps.size()))
            continue;
        DemoEpisode demo{demo_name(trace.id.robot_id, trace.id.episode), source, {}};
        for (const auto& step : trace.steps) {
            if (const auto row = rows.find({trace.id, step.segment, step.step}); row != rows.end()) {
                demo.embeddings.push_back(*row->second);
            }
        }
        out.demos.push_back(std::move(demo));
    }
    return out;
}

Result<CollectedDemos> demos_from_store(const std::string& root, const std::string& task,
                                        const std::string& policy_version, DemoSelection selection) {
    auto folders = episode_store::list_store_episodes(root);
    if (!folders) {
        return folders.error();
    }
    CollectedDemos out;
    for (const auto& folder : folders.value()) {
        auto log = episode_store::read_episode(folder);
        if (!log) {
            out.skipped.push_back(log.error().message);
            continue;
        }
        if (log->header.value("task", "") != task || log->header.value("policy_version", "") != policy_version)
            continue;
        if (!log->summary) continue;
        const bool success = log->summary->value("verdict", "") == "success";
        const bool helped = !log->summary->value("policy_only", true);
        const auto human =
            static_cast<std::size_t>(std::count_if(log->steps.begin(), log->steps.end(), [](const auto& s) {
                return s.source != episode_store::ControlSource::robot;
            }));
        if (!wanted(selection, success, helped, human, log->steps.size())) continue;
        const std::string robot_id = fs::path(folder).parent_path().filename().string();
        DemoEpisode demo{demo_name(robot_id, log->header.value("episode", 0U)), folder, {}};
        // As from a recording: a step whose embedding never came (a policy process's last) is left out.
        for (const auto& s : log->steps) {
            if (!s.embedding.empty()) demo.embeddings.push_back(s.embedding);
        }
        if (demo.embeddings.empty()) {
            out.skipped.push_back(fmt::format("{}: no step has an embedding", folder));
            continue;
        }
        out.demos.push_back(std::move(demo));
    }
    return out;
}

Result<void> write_expert_library(const std::string& folder, const std::vector<DemoEpisode>& demos,
                                  const std::string& task, const std::string& policy_version, bool overwrite) {
    if (demos.empty()) {
        return Error{"no demonstration selected"};
    }
    std::error_code ec;
    if (fs::exists(folder, ec) && !overwrite) {
        return Error{fmt::format("{}: exists (pass --overwrite to replace it)", folder)};
    }
    const std::size_t dimension = demos.front().embeddings.empty() ? 0 : demos.front().embeddings.front().size();
    for (const auto& demo : demos) {
        if (demo.embeddings.empty()) {
            return Error{fmt::format("{}: no embeddings (from {})", demo.name, demo.source)};
        }
        for (std::size_t t = 0; t < demo.embeddings.size(); ++t) {
            if (demo.embeddings[t].size() != dimension) {
                return Error{fmt::format("{} step {}: {} values, the library's others have {} (from {})", demo.name,
                                         t + 1, demo.embeddings[t].size(), dimension, demo.source)};
            }
        }
    }
    const std::string staging = folder + ".partial";
    fs::remove_all(staging, ec);
    fs::create_directories(staging, ec);
    if (ec) {
        return Error{fmt::format("{}: cannot create: {}", staging, ec.message())};
    }
    nlohmann::json manifest{{"task", task},
                            {"policy_version", policy_version},
                            {"dimension", dimension},
                            {"demonstrations", nlohmann::json::array()}};
    for (const auto& demo : demos) {
        float_core::EmbeddingMatrix matrix(static_cast<Eigen::Index>(demo.embeddings.size()),
                                           static_cast<Eigen::Index>(dimension));
        for (std::size_t t = 0; t < demo.embeddings.size(); ++t) {
            std::copy(demo.embeddings[t].begin(), demo.embeddings[t].end(),
                      matrix.row(static_cast<Eigen::Index>(t)).data());
        }
        if (auto written = float_core::write_npy(staging + "/" + demo.name + ".npy", matrix); !written) {
            return written.error();
        }
        manifest["demonstrations"].push_back(
            {{"file", demo.name + ".npy"}, {"steps", demo.embeddings.size()}, {"source", demo.source}});
    }
    std::ofstream(staging + "/library.json") << manifest.dump(2) << '\n';
    fs::remove_all(folder, ec);
    fs::rename(staging, folder, ec);
    if (ec) {
        return Error{fmt::format("{}: cannot move the library into place: {}", folder, ec.message())};
    }
    return success();
}

}  // namespace armada::exporter
