#pragma once

// An operator on the queue topics: publishes its status (idle, busy with a
// robot, away), accepts an offered assignment when free, and ends a session
// with a verdict. The operator app and the simulated operator both run this.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <armada/msg/episode.h>
#include <armada/msg/fleet.h>

#include "armada/common/result.hpp"

namespace armada::dds {
class Participant;
}

namespace armada::fleet {

struct OperatorAgentOptions {
    std::string operator_id;
    std::vector<std::string> tasks;  // served; empty: every task
    int domain_id = 0;
    std::string profile = "loopback";
    // One participant for the whole operator process; null: the agent creates its own.
    std::shared_ptr<dds::Participant> participant;
    // Called on the agent's thread.
    std::function<void(const msg::Assignment&)> on_session_start;
    std::function<void(const msg::Assignment&, msg::AssignmentState how)> on_session_end;
};

class OperatorAgent {
public:
    static Result<std::unique_ptr<OperatorAgent>> start(OperatorAgentOptions options);
    ~OperatorAgent();
    OperatorAgent(const OperatorAgent&) = delete;
    OperatorAgent& operator=(const OperatorAgent&) = delete;

    // Tells the robot that the scene is reset and the operator drives now.
    Result<void> take_over();
    // Ends the current session with a verdict (an EpisodeEvent), then idle.
    Result<void> release(msg::Verdict verdict);
    // Ends the current session handing the robot back to its policy, then idle.
    Result<void> hand_back();
    void set_away(bool away);
    std::optional<msg::Assignment> session() const;
    std::uint64_t sessions_served() const;

    class Impl;

private:
    explicit OperatorAgent(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::fleet
