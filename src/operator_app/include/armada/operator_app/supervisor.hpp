#pragma once

// A simulated full-time supervisor: the human of Sirius-style human-in-the-
// loop learning, who watches every robot all the time instead of waiting for
// a detector. It reads the simulator's scenes (sim_state) and the robots'
// states, and when it sees a policy-controlled robot fail (an injected
// failure the simulator marks, or no progress on the task for `patience`
// steps) it raises a FailureAlert with detector "human" after its reaction
// time, at the current step: the robot asks for an operator without
// rewinding, and the operator takes over from where things went wrong.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "armada/common/result.hpp"
#include "armada/config/common_settings.hpp"

namespace armada::operator_app {

struct SupervisorOptions {
    config::DdsSettings dds;
    std::string supervisor_id = "supervisor";
    int reaction_steps = 5;   // from seeing a failure to raising the alert
    int patience_steps = 25;  // steps without progress that look like a failure
};

struct SupervisorCounters {
    std::uint64_t alerts = 0;
    std::uint64_t failures_seen = 0;     // marked by the simulator
    std::uint64_t stalls_seen = 0;       // no progress for patience_steps
    std::uint64_t malformed_scenes = 0;  // sim_state samples ignored
};

class Supervisor {
public:
    static Result<std::unique_ptr<Supervisor>> start(const SupervisorOptions& options);
    ~Supervisor();
    Supervisor(const Supervisor&) = delete;
    Supervisor& operator=(const Supervisor&) = delete;

    // Watches until stop() returns true.
    void run(const std::function<bool()>& stop);
    SupervisorCounters counters() const;

    class Impl;

private:
    explicit Supervisor(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::operator_app
