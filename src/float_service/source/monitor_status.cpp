// RobotMonitor: what armada/detector_status and the service summary say of a robot.

#include "armada/common/clock.hpp"
#include "monitor_episode.hpp"

namespace armada::float_service {

std::vector<msg::DetectorStatus> RobotMonitor::status() const {
    std::vector<msg::DetectorStatus> statuses;
    msg::InputProblemCounts counts;
    counts.wrong_dimension(problems_[0]);
    counts.invalid_values(problems_[1]);
    counts.step_backwards(problems_[2]);
    counts.step_repeated(problems_[3]);
    counts.step_gap(problems_[4]);
    counts.too_long(problems_[5]);
    counts.ended_episode(problems_[6]);
    counts.stale_segment(problems_[7]);
    counts.no_library(problems_[8]);
    counts.queue_overflow(problems_[9]);
    const auto p50 = static_cast<float>(latencies_ms_.percentile(50.0));
    const auto p90 = static_cast<float>(latencies_ms_.percentile(90.0));
    const auto p99 = static_cast<float>(latencies_ms_.percentile(99.0));
    for (std::size_t d = 0; d < settings_.detectors.size(); ++d) {
        msg::DetectorStatus s;
        s.robot_id(robot_id_);
        s.detector(settings_.detectors[d].name);
        s.service_id(settings_.service_id);
        if (current_) {
            const float_core::DetectorRun& run = current_->runs[d].run;
            s.episode(current_->ref);
            s.segment(current_->segment);
            s.step(static_cast<std::uint32_t>(current_->last_step()));
            if (run.last()) {
                s.evaluated_step(static_cast<std::uint32_t>(run.last()->step));
                s.index(run.last()->index);
            }
            s.has_threshold(run.tracker().threshold().has_value());
            s.threshold(run.tracker().threshold().value_or(0.0));
            s.alerted(run.alert().has_value());
        } else if (!ended_.empty()) {
            const EndedEpisode& last = ended_.back();
            s.episode(last.ref);
            s.segment(last.segment);
            s.step(static_cast<std::uint32_t>(last.last_step));
            s.evaluated_step(static_cast<std::uint32_t>(last.evaluated_step[d]));
            s.index(last.final_index[d].value_or(0.0));
            s.alerted(last.alerted[d]);
        }
        s.evaluations(evaluations_[d]);
        s.skipped_evaluations(skipped_[d]);
        s.latency_p50_ms(p50);
        s.latency_p90_ms(p90);
        s.latency_p99_ms(p99);
        s.problems(counts);
        s.last_problem(last_problem_.substr(0, msg::TEXT_MAX));
        s.stamp_ns(now_ns());
        statuses.push_back(std::move(s));
    }
    return statuses;
}

RobotMonitor::Totals RobotMonitor::totals() const {
    Totals t;
    for (std::size_t d = 0; d < evaluations_.size(); ++d) {
        t.evaluations += evaluations_[d];
        t.skipped += skipped_[d];
    }
    t.alerts = alerts_;
    for (auto count : problems_) {
        t.problems += count;
    }
    return t;
}

}  // namespace armada::float_service
