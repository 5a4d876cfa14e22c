#pragma once

// `armada float serve`: PolicyEmbedding and EpisodeEvent in; FloatIndex,
// FailureAlert, ThresholdState, DetectorStatus and ServiceStatus out.
//
// DDS listener threads only check and enqueue; worker threads evaluate, one
// robot at a time per worker, so robots run in parallel and each robot's
// samples in order. A robot whose samples arrive faster than it is evaluated
// has its newest step evaluated and the skipped ones counted. On start the
// durable embedding and event histories replay every running episode.

#include <cstdint>
#include <memory>
#include <string>

#include "armada/common/loop_watch.hpp"
#include "armada/common/result.hpp"
#include "armada/config/float_config.hpp"

namespace armada::float_service {

struct ServiceSummary {
    std::uint64_t robots = 0;
    std::uint64_t evaluations = 0;
    std::uint64_t skipped_evaluations = 0;
    std::uint64_t alerts = 0;
    std::uint64_t input_problems = 0;   // per-robot causes, see DetectorStatus
    std::uint64_t refused_samples = 0;  // undecodable or over their bounds, or unknown robots
    std::uint64_t refused_verdicts =
        0;  // and takeovers: from a person neither in a session with the robot nor a reviewer
    std::uint64_t calibrations = 0;
};

class FloatService {
public:
    static Result<std::unique_ptr<FloatService>> start(const config::FloatServiceConfig& config);
    ~FloatService();
    FloatService(const FloatService&) = delete;
    FloatService& operator=(const FloatService&) = delete;

    // Finishes the work already received, publishes a last status, stops.
    void stop();
    ServiceSummary summary() const;

    // Its worker loops' beats, for the watchdog (systemd::serve_until_shutdown).
    const LoopWatch& loops() const;

    class Impl;

private:
    explicit FloatService(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::float_service
