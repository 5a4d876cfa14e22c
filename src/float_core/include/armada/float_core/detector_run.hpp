#pragma once

// One rollout's failure detection with one detector: its score, the alert
// tracker on it, and the rebuild that a rewind needs.
// The FLOAT service, `armada float eval`, `armada sim evaluate`/`calibrate`
// and `armada float bench`'s offline baseline run this.

#include <memory>
#include <optional>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/float_core/alert_tracker.hpp"
#include "armada/float_core/detector.hpp"

namespace armada::float_core {

// A rollout's steps as its detectors received them, kept so that a run can
// be rebuilt from them. Steps are numbered from 1.
class RolloutPrefix {
public:
    void append(std::vector<float> embedding, std::optional<ActionSamples> actions, bool human);
    // Drops the steps after `steps` (a rewind).
    void truncate(int steps);

    int steps() const { return static_cast<int>(steps_.size()); }
    StepInput input(int step) const;
    bool human(int step) const { return at(step).human; }
    const std::vector<float>& embedding(int step) const { return at(step).embedding; }
    // The latest step a human drove; 0 when none.
    int last_human_step() const;

private:
    struct Step {
        std::vector<float> embedding;
        std::optional<ActionSamples> actions;  // none: the policy sent no samples with it
        bool human = false;
    };
    const Step& at(int step) const { return steps_[static_cast<std::size_t>(step - 1)]; }

    std::vector<Step> steps_;
};

struct Decision {
    Reading reading;
    std::optional<double> threshold;  // none: no calibration yet, no alert possible
    std::optional<Alert> alert;       // set on the evaluation that raised it, once until a rewind
};

class DetectorRun {
public:
    DetectorRun(DetectorSpec spec, std::shared_ptr<const ExpertLibrary> library);

    const DetectorSpec& spec() const { return spec_; }
    bool on_stride(int step) const { return step % spec_.float_options.stride == 0; }

    void set_threshold(std::optional<double> threshold) { tracker_.set_threshold(threshold); }
    // Rewinds never reach back beyond this step (only raises the floor).
    void set_human_floor(int step) { tracker_.set_human_floor(step); }

    // The next step; a human-driven step raises the floor. Fails, changing nothing, on bad input.
    Result<void> append(const StepInput& input, bool human = false);
    // The index of the steps so far; `may_alert` false records it without
    // alerting. A reading the time budget cut short never alerts: when it
    // crosses the threshold it is finished first (Detector::finish), and the
    // finished value decides.
    Result<Decision> evaluate(bool may_alert = true);
    // append(), then evaluate() when the step is on the stride.
    Result<std::optional<Decision>> step(const StepInput& input);

    // The state of a run over `prefix` (already truncated by a rewind) with
    // no evaluation after its last step: the earlier history stays, the alert
    // re-arms, and rewinds reach back no further than the prefix's last human
    // step or `floor`.
    void rewind(const RolloutPrefix& prefix, int floor);

    const AlertTracker& tracker() const { return tracker_; }
    const std::optional<Alert>& alert() const { return tracker_.alert(); }
    const std::optional<Reading>& last() const { return last_; }
    int steps() const { return detector_->steps(); }

private:
    Result<void> feed(const RolloutPrefix& prefix);

    DetectorSpec spec_;
    std::shared_ptr<const ExpertLibrary> library_;
    std::unique_ptr<Detector> detector_;
    AlertTracker tracker_;
    std::optional<Reading> last_;
};

}  // namespace armada::float_core
