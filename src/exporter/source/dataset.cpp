#include "armada/exporter/dataset.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "armada/episode_store/episode_store.hpp"
#include "armada/messages/episodes.hpp"
#include "armada/recording/episode_trace.hpp"

namespace armada::exporter {

namespace fs = std::filesystem;

namespace {

// One step as the robot recorded it: the state after the step and the action that produced it.
struct RawStep {
    std::uint32_t step = 0;
    std::uint32_t segment = 0;
    std::int64_t stamp_ns = 0;
    std::array<double, 9> pose{};
    double gripper = 0.0;
    std::array<double, 4> displacement{};  // xyz and gripper command
    ActionMode mode = ActionMode::robot;
    std::vector<std::uint8_t> side_jpeg, wrist_jpeg;
};

std::vector<DatasetRow> build_rows(std::vector<RawStep> steps, int pre_intervention_steps) {
    std::vector<DatasetRow> rows;
    for (std::size_t i = 0; i + 1 < steps.size(); ++i) {
        RawStep& now = steps[i];
        const RawStep& next = steps[i + 1];
        DatasetRow row;
        row.step = now.step;
        row.stamp_ns = now.stamp_ns;
        row.tcp_pose = now.pose;
        row.gripper = now.gripper;
        for (std::size_t k = 0; k < 3; ++k) row.action[k] = now.pose[k] + next.displacement[k];
        for (std::size_t k = 0; k < 6; ++k) row.action[3 + k] = next.pose[3 + k];
        row.action[9] = next.displacement[3];
        row.mode = next.mode;
        row.side_jpeg = std::move(now.side_jpeg);
        row.wrist_jpeg = std::move(now.wrist_jpeg);
        rows.push_back(std::move(row));
    }
    for (std::size_t i = 1; i < rows.size(); ++i) {
        if (rows[i].mode != ActionMode::intervention || rows[i - 1].mode != ActionMode::robot) continue;
        for (std::size_t k = i; k-- > 0 && i - k <= static_cast<std::size_t>(pre_intervention_steps);) {
            if (rows[k].mode != ActionMode::robot) break;
            rows[k].mode = ActionMode::pre_intervention;
        }
    }
    return rows;
}

bool selected(const Selection& s, const std::string& task, const std::string& version, const std::string& verdict) {
    const auto in = [](const std::vector<std::string>& list, const std::string& v) {
        return list.empty() || std::find(list.begin(), list.end(), v) != list.end();
    };
    return in(s.tasks, task) && in(s.policy_versions, version) && (!s.successful_only || verdict == "success");
}

std::string episode_name(const std::string& robot, std::uint32_t episode) {
    return fmt::format("{} episode {}", robot, episode);
}

}  // namespace

Collected from_recording(const recording::Recording& recording, const Selection& selection) {
    Collected out;
    struct Steps {
        std::uint32_t segment = 0;
        std::map<std::uint32_t, RawStep> by_step;  // the latest observation of each step
    };
    std::map<recording::EpisodeId, Steps> observed;
    for (const auto& s : recording.observations) {
        const auto& o = s.msg;
        const recording::EpisodeId id{o.robot_id().to_string(), o.episode().task().to_string(),
                                      o.episode().policy_version().to_string(), o.episode().episode()};
        Steps& steps = observed[id];
        if (o.segment() < steps.segment) continue;  // a late sample of a rewound segment
        if (o.segment() > steps.segment) {
            steps.segment = o.segment();
            steps.by_step.erase(steps.by_step.upper_bound(o.step()), steps.by_step.end());
        }
        RawStep raw;
        raw.step = o.step();
        raw.segment = o.segment();
        raw.stamp_ns = o.stamp_ns();
        const auto& p = o.ee_pose();
        std::copy(p.position().begin(), p.position().end(), raw.pose.begin());
        std::copy(p.rot6d().begin(), p.rot6d().end(), raw.pose.begin() + 3);
        raw.gripper = o.gripper();
        raw.displacement = o.action();
        raw.mode = o.action_mode() == 3 ? ActionMode::intervention
                                        : (o.action_mode() == 0 ? ActionMode::human : ActionMode::robot);
        raw.side_jpeg = o.side_cam().data();
        raw.wrist_jpeg = o.wrist_cam().data();
        steps.by_step[o.step()] = std::move(raw);
    }
    const auto traces = recording::episode_traces(recording);
    const std::string source = fmt::format("{}", fmt::join(recording.files, ","));
    for (const auto& trace : traces) {
        const auto& id = trace.id;
        const std::string name = episode_name(id.robot_id, id.episode);
        const std::string verdict = messages::verdict_name(trace.verdict);
        if (trace.outcome == recording::Outcome::unfinished || trace.outcome == recording::Outcome::discarded) {
            out.skipped.push_back(fmt::format("{}: {}", name, recording::outcome_name(trace.outcome)));
            continue;
        }
        if (!selected(selection, id.task, id.policy_version, verdict)) continue;
        const auto found = observed.find(id);
        if (found == observed.end() || found->second.by_step.empty()) {
            out.skipped.push_back(fmt::format("{}: no observations recorded", name));
            continue;
        }
        std::vector<RawStep> steps;
        std::vector<std::uint32_t> missing;
        std::uint32_t expected = 0;
        for (auto& [step, raw] : found->second.by_step) {
            for (; expected < step; ++expected) missing.push_back(expected);
            expected = step + 1;
            if (raw.side_jpeg.empty() || raw.wrist_jpeg.empty()) missing.push_back(step);
            steps.push_back(std::move(raw));
        }
        if (!missing.empty()) {
            out.skipped.push_back(
                fmt::format("{}: the observations of {} step(s) are missing from the recording "
                            "(first: step {}); it is a best-effort topic, the episode store has them",
                            name, missing.size(), missing.front()));
            continue;
        }
        DatasetEpisode e;
        e.robot_id = id.robot_id;
        e.task = id.task;
        e.policy_version = id.policy_version;
        e.episode = id.episode;
        e.operators.assign(trace.operators.begin(), trace.operators.end());
        e.detector = !trace.alerts.empty() ? trace.alerts.front().detector().to_string()
                                           : (trace.indices.empty() ? "" : trace.indices.begin()->first);
        if (const auto points = trace.indices.find(e.detector); points != trace.indices.end()) {
            for (const auto& p : points->second) {
                if (p.has_threshold) e.detector_threshold = p.threshold;
            }
        }
        e.verdict = verdict;
        e.source = source;
        e.rewound_steps = trace.rewound_steps;
        e.rows = build_rows(std::move(steps), selection.pre_intervention_steps);
        out.episodes.push_back(std::move(e));
    }
    return out;
}

Result<Collected> from_store(const std::string& root, const Selection& selection) {
    auto folders = episode_store::list_store_episodes(root);
    if (!folders) {
        return folders.error();
    }
    Collected out;
    for (const auto& folder : folders.value()) {
        auto log = episode_store::read_episode(folder);
        if (!log) {
            out.skipped.push_back(log.error().message);
            continue;
        }
        const auto& h = log->header;
        const std::string task = h.value("task", "");
        const std::string version = h.value("policy_version", "");
        const std::uint32_t episode = h.value("episode", 0U);
        if (!log->summary) {
            out.skipped.push_back(fmt::format("{}: unfinished (no episode.json)", folder));
            continue;
        }
        const std::string verdict = log->summary->value("verdict", "none");
        if (verdict == "discarded") {
            out.skipped.push_back(fmt::format("{}: discarded", folder));
            continue;
        }
        if (!selected(selection, task, version, verdict)) continue;
        if (!log->start) {
            out.skipped.push_back(fmt::format("{}: no step 0 (stored by an armada before 0.4)", folder));
            continue;
        }
        std::vector<RawStep> steps;
        std::string problem;
        std::vector<const episode_store::StepRecord*> records{&*log->start};
        for (const auto& s : log->steps) records.push_back(&s);
        for (const auto* s : records) {
            RawStep raw;
            raw.step = static_cast<std::uint32_t>(s->step);
            raw.segment = s->segment;
            raw.stamp_ns = s->stamp_ns;
            raw.pose = s->pose;
            raw.gripper = s->gripper;
            raw.displacement = s->action;
            raw.mode = static_cast<ActionMode>(static_cast<int>(s->source));
            auto side = episode_store::read_image(folder, "side", s->side);
            auto wrist = episode_store::read_image(folder, "wrist", s->wrist);
            if (!side || !wrist) {
                problem = !side ? side.error().message : wrist.error().message;
                break;
            }
            raw.side_jpeg = std::move(side).value();
            raw.wrist_jpeg = std::move(wrist).value();
            steps.push_back(std::move(raw));
        }
        if (!problem.empty()) {
            out.skipped.push_back(fmt::format("{}: {}", folder, problem));
            continue;
        }
        DatasetEpisode e;
        e.robot_id = fs::path(folder).parent_path().filename().string();
        e.task = task;
        e.policy_version = version;
        e.episode = episode;
        std::set<std::string> operators;
        for (const auto& event : log->events) {
            const std::string kind = event.value("kind", "");
            if (kind == "takeover_start") operators.insert(event.value("operator_id", ""));
            if (kind == "alert" && e.detector.empty()) {
                e.detector = event.value("detector", "");
                e.detector_threshold = event.value("threshold", 0.0);
            }
        }
        e.operators.assign(operators.begin(), operators.end());
        e.verdict = verdict;
        e.source = folder;
        e.rewound_steps = static_cast<std::uint32_t>(log->rewound.size());
        e.rows = build_rows(std::move(steps), selection.pre_intervention_steps);
        out.episodes.push_back(std::move(e));
    }
    return out;
}

}  // namespace armada::exporter
