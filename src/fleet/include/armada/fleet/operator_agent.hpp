#pragma once

// The DDS side of an operator on the queue topics.
//
// OperatorLink carries an OperatorSession's samples: it hands the operator
// every assignment and intervention request (on a DDS thread: the receiver
// only posts them on) and writes the status, acknowledgements and episode
// events the session produced. The simulated operator drives its
// OperatorSession on its own loop through a link.
//
// OperatorAgent is an OperatorSession on a thread of its own behind a link,
// for the operator console (and the queue benchmark).

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <armada/msg/episode.h>
#include <armada/msg/fleet.h>

#include "armada/common/result.hpp"
#include "armada/fleet/operator_session.hpp"
#include "armada/fleet/session_driver.hpp"

namespace armada::dds {
class Participant;
}

namespace armada::fleet {

struct OperatorLinkOptions {
    std::string operator_id;
    int domain_id = 0;
    std::string profile = "loopback";
    // One participant for the whole operator process; null: the link creates its own.
    std::shared_ptr<dds::Participant> participant;
    // Called on a DDS thread: hand over, do not block.
    std::function<void(const msg::Assignment&)> on_assignment;
    std::function<void(const msg::InterventionRequest&)> on_request;
};

class OperatorLink {
public:
    static Result<std::unique_ptr<OperatorLink>> start(OperatorLinkOptions options);
    // No delivery after it returns; waits (bounded) for what was written to be acknowledged.
    ~OperatorLink();
    OperatorLink(const OperatorLink&) = delete;
    OperatorLink& operator=(const OperatorLink&) = delete;

    // The first failure.
    Result<void> write(const OperatorOutputs& outputs);
    Result<void> write(const msg::OperatorStatus& status);
    std::shared_ptr<dds::Participant> participant() const;

    class Impl;

private:
    explicit OperatorLink(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

struct OperatorAgentOptions {
    std::string operator_id;
    std::vector<std::string> tasks;  // served; empty: every task
    int domain_id = 0;
    std::string profile = "loopback";
    std::shared_ptr<dds::Participant> participant;  // as OperatorLinkOptions
    // Called on the agent's thread for what arrives, on the caller's for what
    // the agent's own calls (release, hand_back) end; never under its lock.
    std::function<void(const msg::Assignment&)> on_session_start;
    std::function<void(const msg::Assignment&, msg::AssignmentState how)> on_session_end;
};

class OperatorAgent {
public:
    static Result<std::unique_ptr<OperatorAgent>> start(OperatorAgentOptions options);
    ~OperatorAgent();
    OperatorAgent(const OperatorAgent&) = delete;
    OperatorAgent& operator=(const OperatorAgent&) = delete;

    // See OperatorSession.
    Result<void> take_over();
    Result<void> release(msg::Verdict verdict);
    Result<void> hand_back();
    void set_away(bool away);
    std::optional<msg::Assignment> session() const;
    bool taken_over() const;
    bool away() const;
    std::uint64_t sessions_served() const;

private:
    using Driver = SessionDriver<OperatorSession, OperatorLink>;
    explicit OperatorAgent(OperatorAgentOptions options);
    void report(const OperatorSessionEvent& event) const;

    OperatorAgentOptions options_;
    Driver driver_;
};

}  // namespace armada::fleet
