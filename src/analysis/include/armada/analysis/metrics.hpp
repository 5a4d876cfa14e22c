#pragma once

// The paper's failure-detection metrics (eqs. 6-7) per task, round (policy
// version) and detector, and the fleet's, computed from recorded episodes:
//   TPR = alerted failures / failures, TNR = unalerted successes / successes,
//   accuracy = (TPR + TNR) / 2, weighted accuracy = TPR * SR + TNR * (1 - SR),
//   sample-level TNR = the share of evaluated policy steps of successful
//   episodes whose index stayed at or below the threshold (a recording does
//   not say when a failed episode started failing, so only the episodes the
//   policy finished count), human intervention rate = human steps / steps.
// A rate over an empty set is absent (null in JSON), never 0.
//
// Every figure is computed twice, with the two kinds of label kept apart
// (recording/episode_trace.hpp): against the ground truth where the
// recording carries it (the simulation: would the policy alone have
// finished?), and against what the operators said. Only the first measures
// the detector; the second is what a real fleet, without ground truth, has.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "armada/common/detection_counts.hpp"
#include "armada/common/estimate.hpp"
#include "armada/recording/episode_trace.hpp"

namespace armada::analysis {

struct Distribution {
    std::size_t count = 0;
    double p50 = 0, p90 = 0, p99 = 0, max = 0, mean = 0;
};
Distribution distribution(const std::vector<double>& values);

enum class Labels { ground_truth, operators };
const char* labels_name(Labels labels);  // "ground_truth", "operators"

struct DetectionMetrics {
    std::string task;
    std::string policy_version;  // the round
    std::string detector;        // "none" when no detector ran
    Labels labels = Labels::operators;
    std::uint32_t episodes = 0;  // labelled: policy success or failure
    std::uint32_t successes = 0, failures = 0;
    std::uint32_t true_positives = 0, false_negatives = 0, false_positives = 0, true_negatives = 0;
    // Without a label of this kind: discarded by the operator, no end
    // recorded, or ended without one (no verdict; no ground truth).
    std::uint32_t discarded = 0, unfinished = 0, unlabelled = 0;
    std::optional<double> tpr, tnr, accuracy, weighted_accuracy, success_rate, sample_tnr;
    std::uint64_t negative_steps = 0, true_negative_steps = 0;
    std::uint32_t final_successes = 0;
    // Done in the end, with or without help: the task done (ground truth), or a success verdict (operators).
    std::optional<double> final_success_rate;
    std::uint64_t steps = 0, human_steps = 0;
    std::optional<double> human_intervention_rate;
    std::uint32_t rewinds = 0, rewound_steps = 0, takeovers = 0;
    std::int64_t first_start_ns = 0;  // orders the rounds

    // The proportions of episodes with their Wilson 95 % intervals.
    DetectionCounts counts() const { return {successes, failures, true_positives, true_negatives}; }
    Estimate tpr_interval() const { return counts().tpr_interval(); }
    Estimate tnr_interval() const { return counts().tnr_interval(); }
    Estimate success_rate_interval() const { return wilson(successes, episodes); }
    Estimate final_success_rate_interval() const { return wilson(final_successes, episodes); }

    // Each labelled episode's part in the counts above, for the intervals of
    // the rest: accuracies combine two proportions, and a rate over steps
    // counts steps that within an episode are not independent, so these are
    // percentile-bootstrap 95 % intervals over the episodes.
    struct EpisodePart {
        bool failed = false, alerted = false;
        std::uint64_t negative_steps = 0, true_negative_steps = 0, steps = 0, human_steps = 0;
    };
    std::vector<EpisodePart> parts;
    Estimate accuracy_interval, weighted_accuracy_interval, sample_tnr_interval, human_intervention_interval;
};

struct BusyInterval {
    std::int64_t start_ns = 0, end_ns = 0;
    std::string robot_id;
};

struct OperatorTimeline {
    std::string operator_id;
    std::int64_t first_seen_ns = 0;
    std::vector<BusyInterval> busy;
    double busy_s = 0, observed_s = 0;
    std::optional<double> occupancy;
};

struct FleetMetrics {
    // The work over every recorded episode, labelled or not.
    std::uint32_t episodes = 0, rewinds = 0, rewound_steps = 0, takeovers = 0;
    std::uint64_t steps = 0, human_steps = 0;
    std::optional<double> human_intervention_rate;
    Estimate human_intervention_interval;  // percentile bootstrap over the episodes
    std::uint64_t requests = 0, served = 0, unserved = 0;
    Distribution queue_wait_ms;     // request enqueued -> assignment active
    Distribution alert_latency_ms;  // embedding stamped -> alert stamped
    Distribution index_latency_ms;  // FloatIndex.latency_us
    std::vector<OperatorTimeline> operators;
    std::optional<double> occupancy;  // busy / observed over every operator
    std::int64_t start_ns = 0, end_ns = 0;
};

// The calibration of one (task, policy version, detector) at a moment: what
// adaptive δ did over the run.
struct ThresholdPoint {
    std::string task, policy_version, detector;
    std::int64_t stamp_ns = 0;
    double delta = 0.0;
    bool has_threshold = false;
    double threshold = 0.0;
    std::uint32_t calibration_count = 0;
};

struct Analysis {
    std::vector<std::string> files;
    std::vector<std::string> warnings;
    std::uint64_t undecodable = 0;
    // By task, then round in order of first start, then detector; against the
    // ground truth (empty when no episode carries it) and the operators' labels.
    std::vector<DetectionMetrics> truth_groups;
    std::vector<DetectionMetrics> operator_groups;
    FleetMetrics fleet;
    std::vector<recording::EpisodeTrace> episodes;
    std::vector<ThresholdPoint> thresholds;  // every ThresholdState recorded, in time order
};

Analysis analyze(const recording::Recording& recording);

// The groups of one detector taken together (the whole fleet across tasks
// and rounds; one kind of label): counts summed, rates from the sums.
DetectionMetrics combine(const std::vector<DetectionMetrics>& groups, const std::string& detector);

}  // namespace armada::analysis
