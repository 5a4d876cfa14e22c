#include "armada/float_core/detector_run.hpp"

namespace armada::float_core {

void RolloutPrefix::append(std::vector<float> embedding, std::optional<ActionSamples> actions, bool human) {
    steps_.push_back({std::move(embedding), std::move(actions), human});
}

void RolloutPrefix::truncate(int steps) {
    if (steps < this->steps()) {
        steps_.resize(static_cast<std::size_t>(std::max(steps, 0)));
    }
}

StepInput RolloutPrefix::input(int step) const {
    const Step& s = at(step);
    StepInput input{s.embedding, std::nullopt};
    if (s.actions) {
        input.actions = s.actions->batch();
    }
    return input;
}

int RolloutPrefix::last_human_step() const {
    for (int t = steps(); t >= 1; --t) {
        if (human(t)) {
            return t;
        }
    }
    return 0;
}

DetectorRun::DetectorRun(DetectorSpec spec, std::shared_ptr<const ExpertLibrary> library)
    : spec_(std::move(spec)),
      library_(std::move(library)),
      detector_(make_detector(spec_, library_)),
      tracker_(spec_.rewind_ratio) {}

Result<void> DetectorRun::append(const StepInput& input, bool human) {
    if (auto appended = detector_->append(input); !appended) {
        return appended;
    }
    if (human) {
        tracker_.set_human_floor(detector_->steps());
    }
    return {};
}

Result<Decision> DetectorRun::evaluate(bool may_alert) {
    auto reading = detector_->evaluate();
    if (!reading) {
        return reading.error();
    }
    if (reading->out_of_time && tracker_.would_alert(reading->index, may_alert)) {
        // A solve the budget cut short may sit above its converged value: it
        // never alerts by itself. Finishing it resumes where it stopped.
        auto finished = detector_->finish();
        if (!finished) {
            return finished.error();
        }
        finished->seconds += reading->seconds;
        finished->iterations += reading->iterations;
        reading = std::move(finished);
    }
    last_ = reading.value();
    auto alert = tracker_.observe(reading->step, reading->index, may_alert && !reading->out_of_time);
    return Decision{std::move(reading).value(), tracker_.threshold(), alert};
}

Result<std::optional<Decision>> DetectorRun::step(const StepInput& input) {
    if (auto appended = append(input); !appended) {
        return appended.error();
    }
    if (!on_stride(steps())) {
        return std::optional<Decision>();
    }
    auto decision = evaluate();
    if (!decision) {
        return decision.error();
    }
    return std::optional<Decision>(std::move(decision).value());
}

Result<void> DetectorRun::feed(const RolloutPrefix& prefix) {
    for (int t = 1; t <= prefix.steps(); ++t) {
        if (auto appended = detector_->append(prefix.input(t)); !appended) {
            return appended;
        }
    }
    return {};
}

void DetectorRun::rewind(const RolloutPrefix& prefix, int floor) {
    detector_ = make_detector(spec_, library_);
    (void)feed(prefix);  // every step was accepted before
    tracker_.truncate(prefix.steps(), std::max(prefix.last_human_step(), floor));
    if (last_ && last_->step > prefix.steps()) {
        last_.reset();
    }
}

}  // namespace armada::float_core
