#pragma once

// The service's calibrations: one per (task, policy version, detector),
// changed only by operator verdicts, saved durably after every change and
// announced through a callback (the service publishes ThresholdState).
// Each verdict event is applied once, also across restarts.

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/float_core/calibration.hpp"

namespace armada::float_service {

enum class CalibrationChange {
    add_success,     // a successful policy-only episode's final index joins the set
    false_alarm,     // delta -= step: the threshold rises
    missed_failure,  // delta += step: the threshold falls
};

struct CalibrationUpdate {
    float_core::CalibrationKey key;
    CalibrationChange change = CalibrationChange::add_success;
    double final_index = 0.0;  // for add_success
};

class CalibrationBook {
public:
    using OnChange = std::function<void(const float_core::CalibrationKey&, const float_core::Calibration&)>;

    // A missing state file starts empty. An unreadable one (torn by a disk
    // fault, edited badly) is moved aside to <path>.torn and the book starts
    // from the previous generation, saved as the newest again, logged; an
    // error when there is none or it is unreadable too, or when the book is
    // frozen (an evaluation changes no file).
    // A frozen book applies no verdict (evaluations against a fixed threshold).
    static Result<std::unique_ptr<CalibrationBook>> open(std::string path, double delta_initial, double delta_step,
                                                         bool frozen = false);

    // Called (under the book's lock, so in order) for every created or changed calibration.
    void set_on_change(OnChange on_change);
    // The threshold of `key`, creating its calibration on first use (seeded
    // from `inherit_from` when given and known).
    std::optional<double> threshold(const float_core::CalibrationKey& key, const std::string& inherit_from);
    // Applies one verdict's updates unless `event_key` was applied before;
    // true when applied now.
    bool apply(const std::string& event_key, const std::vector<CalibrationUpdate>& updates);

    std::vector<std::pair<float_core::CalibrationKey, float_core::Calibration>> snapshot() const;
    // The last failure to save, empty when the file is current.
    std::string save_error() const;

private:
    static Result<std::unique_ptr<CalibrationBook>> open_previous(std::string path, const std::string& previous,
                                                                  double delta_initial, double delta_step, bool frozen);
    CalibrationBook(std::string path, float_core::CalibrationStore store, double delta_initial, double delta_step,
                    bool frozen);
    void save_locked();

    std::string path_;
    double delta_initial_;
    double delta_step_;
    bool frozen_;
    mutable std::mutex mutex_;
    float_core::CalibrationStore store_;
    OnChange on_change_;
    std::string save_error_;
};

}  // namespace armada::float_service
