#pragma once

// One robot as the FLOAT service sees it: its current episode's prefix, a
// detector run (float_core::DetectorRun) per configured detector, and every
// sample it refused, by cause. No DDS here: the service hands it batches of
// received samples (on a worker thread, one batch at a time per robot) and
// publishes what comes back.

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <armada/msg/detection.h>
#include <armada/msg/episode.h>
#include <armada/msg/perception.h>

#include "armada/common/statistics.hpp"
#include "armada/float_core/alert_tracker.hpp"
#include "armada/float_core/detector_run.hpp"
#include "armada/float_service/alert_journal.hpp"
#include "armada/float_service/calibration_book.hpp"
#include "armada/float_service/library_cache.hpp"

namespace armada::float_service {

enum class InputProblem {
    wrong_dimension,
    invalid_values,
    step_backwards,
    step_repeated,
    step_gap,
    too_long,
    ended_episode,
    stale_segment,
    no_library,
    queue_overflow,
};
constexpr std::size_t input_problem_kinds = 10;
std::string_view problem_name(InputProblem problem);

struct EmbeddingWork {
    msg::PolicyEmbedding sample;
    // From the durable history (written before its writer matched the
    // service): every step evaluated. Live samples: newest first when behind.
    bool historical = false;
};
struct EventWork {
    msg::EpisodeEvent event;
};
using Work = std::variant<EmbeddingWork, EventWork>;

struct MonitorOutputs {
    std::vector<msg::FloatIndex> indices;
    std::vector<msg::FailureAlert> alerts;
    // Per alert: the stamp of the embedding it was raised at (for the alert journal).
    std::vector<std::int64_t> alert_stamps_ns;
};

struct MonitorSettings {
    std::string service_id = "float";
    std::vector<float_core::DetectorSpec> detectors;
    int alert_detector = -1;  // index into detectors; -1: any detector alerts
    // An operator called the episode's last alert a false alarm: it alerts
    // again only above that alert's index by this fraction, after its step,
    // and rewinds no further back than it. (A deterministic policy rewound
    // onto the same path would cross at the same step, forever.)
    double false_alarm_margin = 0.1;
    LibraryCache* libraries = nullptr;
    CalibrationBook* calibrations = nullptr;
    // Alerts raised before a restart are not raised again (none: no journal).
    const AlertJournal* raised_alerts = nullptr;
    // Service-level problems (an unusable library), reported once each.
    std::function<void(const std::string&)> on_service_problem;
};

class RobotMonitor {
public:
    RobotMonitor(std::string robot_id, const MonitorSettings& settings);
    ~RobotMonitor();
    RobotMonitor(const RobotMonitor&) = delete;
    RobotMonitor& operator=(const RobotMonitor&) = delete;

    // Processes received samples in order. Not thread-safe: one caller at a time.
    MonitorOutputs process(std::span<const Work> batch);
    // A problem found before the sample reached the monitor (e.g. queue overflow).
    void count_problem(InputProblem problem, const std::string& detail);

    // One status per detector (the robot's input problems in each).
    std::vector<msg::DetectorStatus> status() const;
    const std::string& robot_id() const { return robot_id_; }

    struct Totals {
        std::uint64_t evaluations = 0;
        std::uint64_t skipped = 0;
        std::uint64_t alerts = 0;
        std::uint64_t problems = 0;
    };
    Totals totals() const;

    struct Episode;
    struct EndedEpisode;

private:
    // newer[d]: a later sample of the batch is also detector d's candidate.
    void on_embedding(const EmbeddingWork& work, const std::vector<bool>& newer, MonitorOutputs& out);
    void on_event(const msg::EpisodeEvent& event, MonitorOutputs& out);
    bool start_episode(const msg::PolicyEmbedding& sample, MonitorOutputs& out);
    void adopt_orphan_events(Episode& episode);
    void evaluate(std::size_t detector, bool may_alert, MonitorOutputs& out);
    void publish(std::size_t detector, const float_core::Decision& decision, MonitorOutputs& out);
    void emit_index(std::size_t detector, const float_core::Decision& decision, MonitorOutputs& out);
    void raise_alert(std::size_t detector, const float_core::Alert& alert, MonitorOutputs& out);
    void finalize(MonitorOutputs& out);
    void apply_reached_verdicts(Episode& episode);
    void apply_verdict(const msg::EpisodeEvent& event, EndedEpisode& episode);
    // Drops the steps after `steps` from the prefix and rebuilds the runs (a rewind).
    void rewind(int steps);
    void problem(InputProblem problem, const std::string& detail);

    std::string robot_id_;
    const MonitorSettings& settings_;
    std::unique_ptr<Episode> current_;
    std::deque<EndedEpisode> ended_;
    std::deque<msg::EpisodeEvent> orphan_events_;  // for episodes not (yet) seen
    std::array<std::uint64_t, input_problem_kinds> problems_{};
    std::array<bool, input_problem_kinds> logged_{};
    std::string last_problem_;
    std::vector<std::uint64_t> evaluations_;  // per detector, since start
    std::vector<std::uint64_t> skipped_;
    std::uint64_t alerts_ = 0;
    RollingWindow latencies_ms_{1024};  // sample stamped to evaluated, the last evaluations
};

}  // namespace armada::float_service
