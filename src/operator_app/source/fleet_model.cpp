#include "armada/operator_app/fleet_model.hpp"

#include <algorithm>

#include "armada/messages/episodes.hpp"

namespace armada::operator_app {

namespace {

constexpr std::size_t curve_points_max = 1000;  // the longest episode (policy_embedding history)

}  // namespace

RobotView& FleetModel::robot(const std::string& id) {
    RobotView& view = robots_[id];
    view.robot_id = id;
    return view;
}

void FleetModel::on_state(const msg::RobotState& s) {
    std::lock_guard lock(mutex_);
    RobotView& view = robot(s.robot_id().to_string());
    if (view.state && view.state->episode().episode() != s.episode().episode()) {
        view.alert.reset();
    }
    view.state = s;
}

void FleetModel::on_index(const msg::FloatIndex& i) {
    std::lock_guard lock(mutex_);
    RobotView& view = robot(i.robot_id().to_string());
    if (view.curve_episode != i.episode().episode()) {
        view.curve.clear();
        view.curve_episode = i.episode().episode();
    }
    // A rewind restarts the steps after t*: the new segment's value replaces the old.
    while (!view.curve.empty() && view.curve.back().step >= i.step()) {
        view.curve.pop_back();
    }
    if (view.curve.size() < curve_points_max) {
        view.curve.push_back({i.step(), i.index()});
    }
    view.threshold = i.has_threshold() ? std::optional<double>(i.threshold()) : std::nullopt;
}

void FleetModel::on_alert(const msg::FailureAlert& a) {
    std::lock_guard lock(mutex_);
    robot(a.robot_id().to_string()).alert = a;
}

void FleetModel::on_request(const msg::InterventionRequest& r, bool alive) {
    std::lock_guard lock(mutex_);
    const std::string id = r.robot_id().to_string();
    if (!alive) {
        queue_.erase(id);
        return;
    }
    queue_[id] = {id, r.reason(), r.enqueued_ns(), r.index(), r.threshold()};
}

void FleetModel::on_dispatch_status(const msg::DispatchStatus& s) {
    std::lock_guard lock(mutex_);
    if (!dispatcher_ || s.role() == msg::DISPATCHER_ACTIVE || dispatcher_->dispatcher_id() == s.dispatcher_id()) {
        dispatcher_ = s;
    }
}

void FleetModel::on_observation(const msg::Observation& o) {
    std::lock_guard lock(mutex_);
    if (o.robot_id() == session_robot_) {
        session_view_ = o;
    }
}

void FleetModel::on_reference(const msg::RewindReference& r) {
    std::lock_guard lock(mutex_);
    references_[r.robot_id().to_string()] = r;
}

void FleetModel::on_sim_state(const msg::SimState& s) {
    std::lock_guard lock(mutex_);
    if (s.robot_id() == session_robot_) {
        session_sim_ = s;
    }
}

void FleetModel::set_session_robot(const std::string& robot_id) {
    std::lock_guard lock(mutex_);
    if (session_robot_ != robot_id) {
        session_robot_ = robot_id;
        session_view_.reset();
        session_sim_.reset();
    }
}

std::optional<msg::RobotState> FleetModel::robot_state(const std::string& robot_id) const {
    std::lock_guard lock(mutex_);
    const auto found = robots_.find(robot_id);
    return found == robots_.end() ? std::nullopt : found->second.state;
}

std::optional<msg::SimState> FleetModel::session_scene() const {
    std::lock_guard lock(mutex_);
    return session_sim_;
}

FleetSnapshot FleetModel::snapshot() const {
    std::lock_guard lock(mutex_);
    FleetSnapshot s;
    for (const auto& [id, view] : robots_) {
        s.robots.push_back(view);
    }
    for (const auto& [id, entry] : queue_) {
        s.queue.push_back(entry);
    }
    std::sort(s.queue.begin(), s.queue.end(),
              [](const QueueEntry& a, const QueueEntry& b) { return a.enqueued_ns < b.enqueued_ns; });
    s.dispatcher = dispatcher_;
    s.session_view = session_view_;
    // The reference of the rewind the robot stands at: its episode and segment
    // (a newer rewind's may still be on its way, an older one's must not show).
    const auto reference = references_.find(session_robot_);
    const auto robot = robots_.find(session_robot_);
    if (reference != references_.end() && robot != robots_.end() && robot->second.state &&
        messages::same_episode(reference->second.episode(), robot->second.state->episode()) &&
        reference->second.segment() == robot->second.state->segment()) {
        s.session_reference = reference->second;
    }
    s.session_sim = session_sim_;
    return s;
}

}  // namespace armada::operator_app
