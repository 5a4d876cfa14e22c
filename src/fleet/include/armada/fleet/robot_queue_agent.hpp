#pragma once

// The DDS side of a robot on the queue topics.
//
// RobotQueueLink carries a RobotSession's samples: it hands the robot the
// assignments naming it and every operator status (on a DDS thread: the
// receiver only posts them on), and writes what the session produced. One
// Assignment and one OperatorStatus reader per participant serve every robot
// on it: a host running many robots (a simulated fleet) decodes each sample
// once, not once per robot. The robot node drives its RobotSession on its
// control loop through a link.
//
// RobotQueueAgent is a RobotSession on a thread of its own behind a link,
// for a robot program without a control loop (the queue tests and benchmarks).

#include <functional>
#include <memory>
#include <string>

#include <armada/msg/fleet.h>

#include "armada/common/result.hpp"
#include "armada/fleet/robot_session.hpp"
#include "armada/fleet/session_driver.hpp"

namespace armada::dds {
class Participant;
}

namespace armada::fleet {

struct RobotQueueLinkOptions {
    std::string robot_id;
    // Called on a DDS thread: hand over, do not block.
    std::function<void(const msg::Assignment&)> on_assignment;
    std::function<void(const msg::OperatorStatus&)> on_operator_status;
};

class RobotQueueLink {
public:
    static Result<std::unique_ptr<RobotQueueLink>> start(std::shared_ptr<dds::Participant> participant,
                                                         RobotQueueLinkOptions options);
    // No delivery after it returns; waits (bounded) for what was written to be acknowledged.
    ~RobotQueueLink();
    RobotQueueLink(const RobotQueueLink&) = delete;
    RobotQueueLink& operator=(const RobotQueueLink&) = delete;

    // Writes requests, withdrawals (the request again, `withdrawn` set) and acknowledgements; the first failure.
    Result<void> write(const QueueOutputs& outputs);

    class Impl;

private:
    explicit RobotQueueLink(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

struct RobotQueueAgentOptions {
    std::string robot_id;
    // Called on the agent's thread for what arrives, on the caller's for what
    // the agent's own calls (ask_again) change; never under its lock.
    std::function<void(const msg::Assignment&)> on_active;
    std::function<void(const msg::Assignment&)> on_released;
    // Re-requested at the front, under the new request id.
    std::function<void(const msg::Assignment&, const std::string& request_id)> on_operator_lost;
    // The accepted offer ended before its start reached this robot: not
    // served, so re-requested at the front under a new id.
    std::function<void(const std::string& old_request_id, const std::string& new_request_id)> on_requeued;
};

class RobotQueueAgent {
public:
    using Phase = RobotSession::Phase;

    static Result<std::unique_ptr<RobotQueueAgent>> start(std::shared_ptr<dds::Participant> participant,
                                                          RobotQueueAgentOptions options);
    ~RobotQueueAgent();
    RobotQueueAgent(const RobotQueueAgent&) = delete;
    RobotQueueAgent& operator=(const RobotQueueAgent&) = delete;

    // Queues a request; returns its id. (A failed write is logged: the session holds the request.)
    Result<std::string> request(const RequestSpec& spec);
    // Withdraws the waiting request (disposes it).
    Result<void> cancel();
    // Gives up the session being served; see RobotSession::give_up.
    Result<void> ask_again();
    Phase phase() const;

private:
    using Driver = SessionDriver<RobotSession, RobotQueueLink>;
    RobotQueueAgent(RobotQueueAgentOptions options, std::string request_prefix);
    void report(const RobotSessionEvent& event) const;

    RobotQueueAgentOptions options_;
    Driver driver_;
};

}  // namespace armada::fleet
