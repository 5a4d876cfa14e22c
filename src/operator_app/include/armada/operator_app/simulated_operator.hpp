#pragma once

// The simulated operator: a person at a workstation, played by a program so
// the fleet runs without people. It takes the queue's assignments like a real
// operator (the same OperatorSession, driven on its own command loop) and,
// in teleop behaviour, does what ARMADA's
// operators do: waits for the robot's scene reset, takes over, steers the arm
// through TeleopCommand with the simulation's recovery controller (reading
// the robot's RobotState and the sim_state debug topic) and, once the task is
// done, accepts the episode (verdict success); or hands back after N steps.
// Before taking over it judges the alert as a person would: when the robot
// was not really failing (the simulation's counterfactual, through
// `Judgement` with the configured error rate) it says false alarm and the
// policy continues.

#include <cstdint>
#include <functional>
#include <memory>

#include "armada/common/result.hpp"
#include "armada/config/operator_config.hpp"

namespace armada::operator_app {

struct SimulatedOperatorCounters {
    std::uint64_t sessions = 0;
    std::uint64_t takeovers = 0;
    std::uint64_t commands = 0;
    std::uint64_t accepted = 0;  // task finished, verdict success
    std::uint64_t handed_back = 0;
    std::uint64_t false_alarms = 0;  // the robot was not failing: verdict false alarm, no takeover
    std::uint64_t gave_up = 0;       // teleop_timeout_s passed: verdict failure
};

class SimulatedOperator {
public:
    static Result<std::unique_ptr<SimulatedOperator>> start(const config::OperatorConfig& config);
    ~SimulatedOperator();
    SimulatedOperator(const SimulatedOperator&) = delete;
    SimulatedOperator& operator=(const SimulatedOperator&) = delete;

    // Works sessions on the calling thread until stop() returns true, or
    // until another operator process with this id is found that started first.
    void run(const std::function<bool()>& stop);
    // That process's participant name, after run() stopped for it; else empty.
    std::string duplicate_of() const;
    SimulatedOperatorCounters counters() const;

    class Impl;

private:
    explicit SimulatedOperator(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::operator_app
