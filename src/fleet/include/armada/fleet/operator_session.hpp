#pragma once

// One operator's side of the intervention queue, without DDS: its status
// (idle, busy with a robot, away), the offer it accepted, the session it
// serves and how it ends it. The one owner of that state for an operator.
// Its driver (the simulated operator's loop, or OperatorAgent on a thread of
// its own for the operator console) feeds it the samples it receives and
// writes what it produced (take_outputs()); sessions starting and ending come
// out as events (take_events()).

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <armada/msg/episode.h>
#include <armada/msg/fleet.h>

#include "armada/common/result.hpp"

namespace armada::fleet {

struct OperatorSessionEvent {
    enum class Kind { started, ended };
    Kind kind;
    msg::Assignment assignment;
    // ended: RELEASED when this operator ended it, REVOKED when the queue took it away.
    msg::AssignmentState how = msg::ASSIGNMENT_RELEASED;
};

struct OperatorOutputs {
    std::optional<msg::OperatorStatus> status;  // the newest, when it changed
    std::vector<msg::AssignmentAck> acks;
    std::vector<msg::EpisodeEvent> events;
};

class OperatorSession {
public:
    // An accepted offer neither republished nor activated for this long was
    // lost with its dispatcher: the operator is free again, and says which
    // offer it dropped (its robot may have been told the session started).
    // Beyond the participant lease, until which a successor's re-offer of it
    // is dropped by readers still counting the dead dispatcher as the owner.
    static std::int64_t offer_lapse_for(std::chrono::nanoseconds participant_lease) {
        return participant_lease.count() + 1'000'000'000;
    }

    OperatorSession(std::string operator_id, std::vector<std::string> tasks, std::int64_t now,
                    std::int64_t offer_lapse_ns = offer_lapse_for(std::chrono::seconds(4)));

    void on_assignment(const msg::Assignment& assignment, std::int64_t now);
    void on_request(const msg::InterventionRequest& request);
    void tick(std::int64_t now);

    // Tells the robot that the scene is reset and the operator drives now.
    Result<void> take_over(std::int64_t now);
    // Ends the session with a verdict.
    Result<void> release(msg::Verdict verdict, std::int64_t now);
    // Ends the session handing the robot back to its policy.
    Result<void> hand_back(std::int64_t now);
    void set_away(bool away, std::int64_t now);
    // The status to leave with: offline at once instead of after the liveliness lease.
    msg::OperatorStatus offline(std::int64_t now) const;

    // The active session.
    std::optional<msg::Assignment> session() const;
    bool taken_over() const { return taken_over_; }
    bool away() const { return away_; }
    std::uint64_t sessions_served() const { return served_; }
    const std::string& operator_id() const { return operator_id_; }

    std::vector<OperatorSessionEvent> take_events();
    OperatorOutputs take_outputs();

private:
    void publish_status(std::int64_t now);
    void ack(const msg::Assignment& assignment, bool accepted, std::int64_t now);
    void end(const msg::Assignment& assignment, msg::AssignmentState how, const msg::SessionOutcome& outcome,
             std::int64_t now);
    Result<void> finish(msg::EpisodeEventKind kind, const msg::SessionOutcome& outcome, std::int64_t now);
    void event(msg::EpisodeEventKind kind, msg::Verdict verdict, std::int64_t now);

    std::string operator_id_;
    std::vector<std::string> tasks_;
    std::optional<msg::Assignment> held_;  // the accepted offer, or the session when active_
    bool active_ = false;
    bool taken_over_ = false;  // in this session
    bool away_ = false;
    std::int64_t offer_seen_ns_ = 0;
    std::int64_t offer_lapse_ns_;
    msg::SessionEnd last_ended_;
    msg::SessionDropped last_dropped_;                  // never started, even if its activation arrives late
    std::map<std::string, msg::EpisodeRef> requested_;  // robot -> the episode of its latest request
    std::uint64_t served_ = 0;
    std::uint64_t event_counter_ = 0;
    std::vector<OperatorSessionEvent> events_;
    OperatorOutputs out_;
};

}  // namespace armada::fleet
