#pragma once

// One robot's side of the intervention queue, without DDS: its request, the
// offer it accepted and the operator session it is served in. The one owner
// of that state on the robot. Its driver (the robot node's control loop, or
// RobotQueueAgent for a robot with no loop of its own) feeds it the samples
// it receives, stamped on arrival, and writes what it produced
// (take_outputs()); the session's changes come out as events (take_events()).
//
// A session ends once, with its outcome: the operator's status naming it,
// the dispatcher's RELEASED and the operator's closing EpisodeEvent all carry
// the outcome, and the first to arrive ends it. Nothing here depends on the
// order in which samples of different topics arrive.

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <armada/msg/episode.h>
#include <armada/msg/fleet.h>

namespace armada::fleet {

struct RequestSpec {
    msg::EpisodeRef episode;
    std::uint32_t step = 0;
    msg::RequestReason reason = msg::REASON_FLOAT_ALERT;
    double index = 0.0;
    double threshold = 0.0;
    std::uint32_t rewind_step = 0;
};

struct RobotSessionEvent {
    enum class Kind {
        started,        // the session is active: the operator resets the scene
        taken_over,     // the operator drives now
        ended,          // with `outcome` (unknown when `outcome_known` is false)
        operator_lost,  // mid-session; the request is queued again, at the front
        requeued,       // the accepted offer ended before it started: queued again under `request_id`
        re_asked,       // waited stuck_after without an offer: the request was written again
    };
    Kind kind;
    msg::Assignment assignment;
    msg::SessionOutcome outcome;
    bool outcome_known = false;
    std::string request_id;  // requeued: the new request's id
    std::string why;         // which message told, for the log
};

// What the driver writes on the queue topics.
struct QueueOutputs {
    std::vector<msg::InterventionRequest> requests;
    std::vector<msg::InterventionRequest> withdrawals;  // written again with `withdrawn` set
    std::vector<msg::AssignmentAck> acks;

    bool empty() const { return requests.empty() && withdrawals.empty() && acks.empty(); }
};

class RobotSession {
public:
    enum class Phase { idle, waiting, offered, served };
    static const char* phase_name(Phase phase);

    // A request that waited this long without an offer is written again: a
    // dispatcher that lost it (or never got it) queues it, one that has it
    // changes nothing (a duplicate of the live request).
    static constexpr std::int64_t default_stuck_after_ns = 30'000'000'000;

    // `request_prefix` makes request ids unique across restarts of the robot.
    RobotSession(std::string robot_id, std::string request_prefix,
                 std::int64_t stuck_after_ns = default_stuck_after_ns);

    // Time passing with no sample: a waiting request is asked again once stuck.
    void tick(std::int64_t now);
    std::uint64_t re_asked() const { return re_asked_; }

    // Queues a request (replacing a waiting one); returns its id.
    std::string request(const RequestSpec& spec, std::int64_t now);
    // Withdraws the waiting or offered request (refusing the offer it held,
    // so no restarted dispatcher recovers it as accepted); nothing when there is none.
    void withdraw(std::int64_t now);
    // Gives up the session being served (its operator is alive but silent):
    // asks again at the front; the dispatcher revokes the old assignment.
    // False when no session is being served.
    bool give_up(std::int64_t now);

    void on_assignment(const msg::Assignment& assignment, std::int64_t now);
    void on_operator_status(const msg::OperatorStatus& status, std::int64_t now);
    // An operator's event: the ones naming this robot's session matter.
    void on_operator_event(const msg::EpisodeEvent& event, std::int64_t now);

    Phase phase() const { return phase_; }
    // The session being served.
    const std::optional<msg::Assignment>& session() const { return serving_; }
    // The operator of the session being served, or of the last one.
    const std::string& operator_id() const { return operator_id_; }
    // The operator whose teleop commands this robot listens for: the one of the
    // offer it accepted or of the session it serves; empty when none.
    std::string commanding_operator() const;
    bool taken_over() const { return taken_over_; }
    // A teleop command's sender is the session's operator, in this session.
    bool commands_from(const std::string& operator_id, const std::string& assignment_id) const;

    std::vector<RobotSessionEvent> take_events();
    QueueOutputs take_outputs();

private:
    void ack(const msg::Assignment& assignment, bool accepted, std::int64_t now);
    void start(const msg::Assignment& assignment);
    void end(const std::string& assignment_id, const std::optional<msg::SessionOutcome>& outcome, std::string why,
             std::int64_t now);
    enum class Place { front, kept };  // ask again at the front, or with the request's own reason
    void ask_again(RobotSessionEvent::Kind kind, const msg::Assignment& assignment, std::string why, std::int64_t now,
                   Place place = Place::front);
    std::string next_request_id();
    // The assignment id this robot holds (served or accepted), empty when none.
    std::string held_id() const;
    bool is_over(const std::string& assignment_id) const;
    void remember_over(const std::string& assignment_id);

    std::string robot_id_;
    std::string prefix_;
    std::int64_t stuck_after_ns_;
    std::int64_t asked_ns_ = 0;  // the request written, or an offer of it seen, last
    std::uint64_t re_asked_ = 0;
    std::uint64_t counter_ = 0;
    Phase phase_ = Phase::idle;
    std::optional<msg::InterventionRequest> request_;  // the live (or last served) request
    std::optional<msg::Assignment> offered_;           // the offer accepted, not yet active
    std::optional<msg::Assignment> serving_;
    std::string operator_id_;
    bool taken_over_ = false;
    std::deque<std::string> ended_;  // the latest assignment ids over: their late copies change nothing
    std::vector<RobotSessionEvent> events_;
    QueueOutputs out_;
};

}  // namespace armada::fleet
