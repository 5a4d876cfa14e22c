#pragma once

// A robot on the queue topics: puts its intervention request in the queue,
// acknowledges the assignment offered for it, withdraws the request once it is
// served, and asks again, at the front of the queue, when its operator is lost
// mid-session. The robot node runs this; tests run many of them.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <armada/msg/fleet.h>

#include "armada/common/result.hpp"

namespace armada::dds {
class Participant;
}

namespace armada::fleet {

struct RequestSpec {
    msg::EpisodeRef episode;
    std::uint32_t step = 0;
    msg::RequestReason reason = msg::REASON_FLOAT_ALERT;
    double index = 0.0;
    double threshold = 0.0;
    std::uint32_t rewind_step = 0;
};

struct RobotQueueAgentOptions {
    std::string robot_id;
    // Called on the agent's thread.
    std::function<void(const msg::Assignment&)> on_active;
    std::function<void(const msg::Assignment&)> on_released;
    std::function<void(const msg::Assignment&)> on_operator_lost;  // re-requested at the front
    // The session this robot accepted ended before its start reached it (a
    // restarted dispatcher's ACTIVE can wait out the killed one's ownership
    // of the instance): not served, so re-requested at the front under a new id.
    std::function<void(const std::string& old_request_id, const std::string& new_request_id)> on_requeued;
};

class RobotQueueAgent {
public:
    enum class Phase { idle, waiting, offered, served };

    static Result<std::unique_ptr<RobotQueueAgent>> start(
        std::shared_ptr<dds::Participant> participant, RobotQueueAgentOptions options);
    ~RobotQueueAgent();
    RobotQueueAgent(const RobotQueueAgent&) = delete;
    RobotQueueAgent& operator=(const RobotQueueAgent&) = delete;

    // Queues a request; returns its id.
    Result<std::string> request(const RequestSpec& spec);
    // Withdraws the waiting request (disposes it).
    Result<void> cancel();
    // Gives up the session being served (its operator is alive but silent):
    // asks again at the front, as if the operator were lost; the dispatcher
    // revokes the old assignment. on_operator_lost runs.
    Result<void> ask_again();
    Phase phase() const;

    class Impl;

private:
    explicit RobotQueueAgent(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::fleet
