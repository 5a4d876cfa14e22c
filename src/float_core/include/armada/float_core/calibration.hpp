#pragma once

// FLOAT's threshold: Lambda = the (100 - delta)-th percentile (numpy's linear
// interpolation) of the final index of every successful episode seen so far.
// Operator verdicts move delta: a false alarm (alert, but the robot was fine)
// lowers delta, raising Lambda so alerts get rarer; a missed failure raises
// delta, lowering Lambda. delta stays within [0, 100].

#include <deque>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/common/statistics.hpp"

namespace armada::float_core {

using armada::percentile;

struct CalibrationKey {
    std::string task;
    std::string policy_version;
    std::string detector = "float";
    auto operator<=>(const CalibrationKey&) const = default;
};

class Calibration {
public:
    explicit Calibration(double delta = 10.0) : delta_(delta) {}

    // No threshold until the first successful episode: no alert without one.
    std::optional<double> threshold() const;
    double delta() const { return delta_; }
    const std::vector<double>& successes() const { return successes_; }
    const std::string& inherited_from() const { return inherited_from_; }

    void add_success(double final_index) { successes_.push_back(final_index); }
    void false_alarm(double step) { set_delta(delta_ - step); }
    void missed_failure(double step) { set_delta(delta_ + step); }
    void set_delta(double delta);
    void set_inherited_from(std::string version) { inherited_from_ = std::move(version); }
    void set_successes(std::vector<double> values) { successes_ = std::move(values); }

private:
    double delta_;
    std::vector<double> successes_;
    std::string inherited_from_;  // the version whose calibration seeded this one
};

// Every (task, policy version)'s calibration, persisted as a small versioned
// YAML file written durably (temporary file synced, then renamed), the
// generation it replaced kept beside it (previous_path).
class CalibrationStore {
public:
    static constexpr int format_version = 1;

    // A missing file is an empty store; a malformed one an error naming file, line and key.
    static Result<CalibrationStore> load(const std::string& path);
    Result<void> save(const std::string& path) const;
    // Where save() keeps the generation it replaced.
    static std::string previous_path(const std::string& path);

    // The calibration of `key`; created on first use, seeded from
    // `inherit_from`'s (same task and detector) when that exists, flagged as inherited.
    Calibration& get(const CalibrationKey& key, double initial_delta, const std::string& inherit_from = "");
    const Calibration* find(const CalibrationKey& key) const;
    const std::map<CalibrationKey, Calibration>& all() const { return calibrations_; }

    // Verdict events already applied, so that one replayed after a restart
    // (episode events are durable) changes nothing twice. The newest
    // `applied_events_kept` are kept.
    static constexpr std::size_t applied_events_kept = 4096;
    bool applied(const std::string& event_key) const;
    void mark_applied(std::string event_key);
    const std::deque<std::string>& applied_events() const { return applied_events_; }

private:
    std::map<CalibrationKey, Calibration> calibrations_;
    std::deque<std::string> applied_events_;
};

}  // namespace armada::float_core
