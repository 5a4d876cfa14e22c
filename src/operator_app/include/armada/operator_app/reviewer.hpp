#pragma once

// A simulated reviewer: the person who looks at every episode that ends at
// the step cap without anybody's verdict while it watches, and says how it
// went (once per episode). A failure no
// alert was raised for is a missed failure, which lowers FLOAT's threshold
// (adaptive δ). It judges from the ground truth the robot carries on its
// EPISODE_END event (the simulation's; a real robot carries none, and then
// the reviewer says nothing) through `Judgement`, with its error rate.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "armada/common/result.hpp"
#include "armada/config/common_settings.hpp"

namespace armada::operator_app {

struct ReviewerOptions {
    config::DdsSettings dds;
    std::string reviewer_id = "reviewer";
    double judgement_error = 0.0;  // chance of calling a failure a success, or the other way round
    std::uint32_t seed = 1;
};

struct ReviewerCounters {
    std::uint64_t reviewed = 0;
    std::uint64_t successes = 0;
    std::uint64_t failures = 0;         // alerted, and it did fail
    std::uint64_t missed_failures = 0;  // no alert, and it failed
    std::uint64_t without_truth = 0;    // ended without a verdict, but the robot cannot tell how it went
};

class Reviewer {
public:
    static Result<std::unique_ptr<Reviewer>> start(const ReviewerOptions& options);
    ~Reviewer();
    Reviewer(const Reviewer&) = delete;
    Reviewer& operator=(const Reviewer&) = delete;

    // Reviews until stop() returns true.
    void run(const std::function<bool()>& stop);
    ReviewerCounters counters() const;

    class Impl;

private:
    explicit Reviewer(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::operator_app
