#pragma once

// What a robot keeps of its episodes in the episode store: one writer per
// running episode, the last ended episode while a reviewer may still judge
// it, and the store's problems, reported once each. A store that fails never
// stops the robot: its steps are then not stored, and counted.

#include <armada/msg/common.h>
#include <armada/msg/episode.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armada/episode_store/episode_store.hpp"

namespace armada::robot {

class EpisodeJournal {
public:
    // `data_dir` empty: nothing is stored. `errors` counts the store's failures.
    EpisodeJournal(std::string data_dir, std::string robot_id, std::uint64_t& errors)
        : data_dir_(std::move(data_dir)), robot_id_(std::move(robot_id)), errors_(errors) {}

    void start(std::uint32_t episode, const nlohmann::json& header);
    void append_step(episode_store::StepRecord step, const std::vector<std::uint8_t>& side_jpeg,
                     const std::vector<std::uint8_t>& wrist_jpeg);
    void event(const nlohmann::json& event);
    // A step's embedding that arrived after the step (a policy process's):
    // an "embedding" line in the running episode or, arriving after it
    // ended, in the last one (its writer stays open until the next start);
    // whether a line was written.
    bool step_embedding(std::uint32_t segment, int step, const std::vector<float>& embedding);
    // The episode's summary. One no verdict ended stays open for a reviewer's
    // (`truth_known`: a simulated reviewer can judge it).
    void finish(const msg::EpisodeRef& ref, const nlohmann::json& summary, bool judged, bool truth_known);
    // The running episode ends without a summary (the node stopped).
    void interrupt() {
        writer_.reset();
        ended_writer_.reset();
    }

    // A reviewer's verdict on the last ended episode, when it judges it: the
    // store's summary records it; the first verdict judges it.
    bool review(const msg::EpisodeEvent& verdict);
    bool awaiting_review() const { return unjudged_ && unjudged_->truth_known; }
    // The last problem, empty when none.
    const std::string& problem() const { return problem_; }

private:
    void report(const Result<void>& result);
    void stop_on_failure(const Result<void>& written);

    struct Unjudged {
        msg::EpisodeRef ref;
        std::string directory;  // its store folder, empty when none
        nlohmann::json summary;
        bool truth_known = false;
    };

    std::string data_dir_;
    std::string robot_id_;
    std::uint64_t& errors_;
    std::optional<episode_store::EpisodeWriter> writer_;
    std::optional<episode_store::EpisodeWriter> ended_writer_;  // the last ended episode's, for late embeddings
    std::optional<Unjudged> unjudged_;
    std::string problem_;
};

}  // namespace armada::robot
