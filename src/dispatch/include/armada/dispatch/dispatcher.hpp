#pragma once

// The dispatcher's decisions, without DDS: which waiting intervention request
// goes to which idle operator, acknowledgements, timeouts, releases, lost
// operators, and the state rebuilt from durable topics after a restart. The
// service feeds it samples and publishes the assignments it produces.
//
// An assignment is OFFERED, becomes ACTIVE when both the robot and the
// operator acknowledge it, and ends RELEASED (the operator's status goes idle
// naming it) or REVOKED (refused, timed out, cancelled, operator lost).

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <armada/msg/fleet.h>

#include "armada/common/recent_set.hpp"
#include "armada/common/statistics.hpp"
#include "armada/config/dispatch_config.hpp"

namespace armada::dispatch {

struct Waiting {
    msg::InterventionRequest request;
    std::int64_t seen_ns = 0;
    bool front = false;                              // re-queued after its operator was lost
    std::map<std::string, std::int64_t> refused_by;  // operator -> until when it is not asked again
};

// Orders waiting requests: the lowest key is served first. Requests put back
// at the front (their operator was lost) come before all others in every policy.
class PriorityPolicy {
public:
    using Key = std::array<double, 3>;
    virtual ~PriorityPolicy() = default;
    virtual std::string_view name() const = 0;
    virtual Key key(const Waiting& waiting, std::int64_t now_ns) const = 0;
};

std::unique_ptr<PriorityPolicy> make_policy(config::DispatchPolicy policy, double ageing_per_s);

struct DispatcherOptions {
    std::string dispatcher_id = "dispatch";
    std::string instance;  // unique per start: assignment ids never repeat across restarts
    config::DispatchPolicy policy = config::DispatchPolicy::fifo;
    double ageing_per_s = 0.01;
    std::int64_t ack_timeout_ns = 5'000'000'000;
    std::int64_t republish_ns = 1'000'000'000;
    // How long a RELEASED or REVOKED is repeated: beyond the participant lease
    // (dds::participant_lease), for which readers still count a killed
    // predecessor as the owner and drop what this dispatcher writes.
    std::int64_t ending_for_ns = 6'000'000'000;
    std::set<std::string> robots;  // empty: any
    std::set<std::string> tasks;   // empty: any
};

class Dispatcher {
public:
    explicit Dispatcher(DispatcherOptions options);

    void on_request(const msg::InterventionRequest& request, std::int64_t now);
    // The robot wrote its request again withdrawn: served or cancelled.
    void on_request_withdrawn(const msg::InterventionRequest& request, std::int64_t now);
    // The robot's request writer is gone.
    void on_request_gone(const std::string& robot_id, std::int64_t now);
    void on_operator_status(const msg::OperatorStatus& status, std::int64_t now);
    // Liveliness lost, or the status instance gone.
    void on_operator_gone(const std::string& operator_id, std::int64_t now);
    // Its process restarted (a new writer speaks for it): the sessions it held end, as with a lost one.
    void on_operator_restarted(const std::string& operator_id, std::int64_t now);
    void on_ack(const msg::AssignmentAck& ack, std::int64_t now);
    // An assignment another dispatcher owns (readers see only the owner's):
    // adopted, so a standby mirrors the primary and a restarted one continues.
    void on_assignment(const msg::Assignment& assignment, std::int64_t now);

    // False while recovering or standing by: state is kept, nothing decided.
    void set_deciding(bool deciding, std::int64_t now);
    bool deciding() const { return deciding_; }
    // Timeouts, republishing, new offers.
    void tick(std::int64_t now);
    // Assignments to publish since the last call, in order.
    std::vector<msg::Assignment> take_outputs();

    msg::DispatchStatus status(std::int64_t now) const;
    std::size_t queue_length() const;

private:
    struct Current {
        msg::Assignment assignment;
        bool robot_ack = false;
        bool operator_ack = false;
        std::int64_t offered_ns = 0;
        std::int64_t published_ns = 0;
    };
    struct OperatorView {
        msg::OperatorStatus status;
        bool alive = true;
        std::int64_t idle_since_ns = 0;
    };

    bool admissible(const msg::InterventionRequest& request, std::string& why) const;
    bool idle(const std::string& operator_id) const;
    bool serves(const OperatorView& op, const std::string& task) const;
    void offer(Waiting& waiting, const std::string& operator_id, std::int64_t now);
    void publish(Current& current, msg::AssignmentState state, std::int64_t now);
    void revoke(const std::string& robot_id, const std::string& why, std::int64_t now);
    void release(const std::string& robot_id, const msg::SessionOutcome& outcome, std::int64_t now);
    void activate(const std::string& robot_id, std::int64_t now);
    void operator_unavailable(const std::string& operator_id, const std::string& why, std::int64_t now);
    void recover(std::int64_t now);
    void release_orphan(const msg::OperatorStatus& status, std::int64_t now);
    void reject(const std::string& robot_id, const std::string& why);
    void remember_served(const std::string& robot_id, const std::string& request_id);
    bool was_served(const std::string& robot_id, const std::string& request_id) const;

    DispatcherOptions options_;
    std::unique_ptr<PriorityPolicy> policy_;
    bool deciding_ = false;
    std::map<std::string, Waiting> waiting_;                     // robot -> its live request
    std::map<std::string, msg::InterventionRequest> withdrawn_;  // robot -> its last withdrawn request
    std::map<std::string, Current> current_;                     // robot -> its offered or active assignment
    std::map<std::string, std::pair<Current, int>> ending_;      // robot -> its last ended one, repeats left
    std::map<std::string, OperatorView> operators_;
    std::map<std::pair<std::string, int>, msg::AssignmentAck> acks_;  // (robot, party) -> latest
    std::map<std::string, std::deque<std::string>> served_;           // robot -> request ids served
    std::set<std::string> rejected_logged_;
    // Assignments whose release or revocation went out: never recovered. An operator's status names only its
    // last session, so the newest 65,536 are plenty, and a dispatcher that runs for months stays small.
    RecentSet ended_ids_{65536};
    std::vector<msg::Assignment> outputs_;
    std::uint64_t counter_ = 0;
    std::uint64_t served_count_ = 0;
    std::uint64_t reassignments_ = 0;
    std::uint64_t rejected_ = 0;
    RollingWindow waits_ms_{1024};  // request enqueued to assignment active
};

}  // namespace armada::dispatch
