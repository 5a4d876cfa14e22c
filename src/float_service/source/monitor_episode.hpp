#pragma once

// RobotMonitor's episode state, shared by its sources (internal).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <armada/msg/episode.h>
#include <armada/msg/perception.h>

#include "armada/float_core/calibration.hpp"
#include "armada/float_core/detector_run.hpp"
#include "armada/float_service/robot_monitor.hpp"

namespace armada::float_service {

std::string describe(const msg::EpisodeRef& ref);
std::string describe(const msg::PolicyEmbedding& sample);  // its episode, segment and step

// What verdicts need to know of an episode, kept after it ended.
struct RobotMonitor::EndedEpisode {
    msg::EpisodeRef ref;
    std::vector<float_core::CalibrationKey> keys;    // per detector
    std::vector<std::optional<double>> final_index;  // per detector, set when it ended
    std::vector<bool> alerted;                       // crossed its threshold in the episode
    std::vector<bool> false_alarm_counted;
    std::vector<bool> missed_failure_counted;
    bool policy_only = true;  // no human step, takeover or rewind
    // Where the episode stood when it ended (for the status).
    std::uint32_t segment = 0;
    int last_step = 0;
    std::vector<int> evaluated_step;  // per detector
};

// A detector's run and how the service scheduled it.
struct MonitoredRun {
    float_core::DetectorRun run;
    bool unevaluated = false;  // a candidate step was skipped and nothing newer evaluated yet
    std::uint64_t skipped_in_episode = 0;
};

struct RobotMonitor::Episode {
    msg::EpisodeRef ref;
    std::shared_ptr<const float_core::ExpertLibrary> library;
    std::string inherit_from;
    std::uint32_t segment = 0;
    float_core::RolloutPrefix prefix;
    std::int64_t first_stamp_ns = 0;  // of the first embedding this service saw: tells episodes of one number apart
    std::int64_t last_stamp_ns = 0;
    bool last_historical = false;
    std::vector<MonitoredRun> runs;
    bool alert_raised = false;  // a FailureAlert went out in this segment
    struct Vetted {
        int step = 0;
        // Each detector's own index at that step (detectors' scales differ): none if it read no such step.
        std::vector<std::optional<double>> index;
    };
    std::optional<Vetted> last_alert;  // the last FailureAlert that went out
    std::optional<Vetted> vetted;      // an alert an operator called a false alarm

    int last_step() const { return prefix.steps(); }
    // Detector d's threshold in this episode, and whether `step` may alert.
    std::optional<double> threshold(std::size_t d, std::optional<double> calibrated, double margin) const {
        if (!calibrated || !vetted || !vetted->index[d]) return calibrated;
        return std::max(*calibrated, *vetted->index[d] * (1.0 + margin));
    }
    bool vetted_step(int step) const { return vetted && step <= vetted->step; }
    int vetted_floor() const { return vetted ? vetted->step : 0; }  // alerts come after it
    std::optional<int> end_step;  // the end is known: finalize when the prefix reaches it
    bool known_ended = false;     // ended before this service saw it (recovery): no alerts
    std::vector<msg::EpisodeEvent> pending_verdicts;
    EndedEpisode outcome;
};

// Why a sample cannot extend the episode's prefix.
struct Refusal {
    InputProblem problem;
    std::string detail;
};
// Checks `sample` against the episode's library and position; a later
// segment is accepted (a rewind), a step gap too (filled by the caller).
std::optional<Refusal> check_embedding(const msg::PolicyEmbedding& sample, const RobotMonitor::Episode& episode);
// The sample's action batch, none when it sent none; an unusable batch is an error.
Result<std::optional<float_core::ActionSamples>> action_samples(const msg::PolicyEmbedding& sample);

}  // namespace armada::float_service
