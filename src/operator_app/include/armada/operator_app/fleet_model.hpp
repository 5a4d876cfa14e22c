#pragma once

// What the operator console shows, gathered from the fleet's topics (DDS
// threads write, the window thread takes snapshots). No DDS in here.

#include <armada/msg/control.h>
#include <armada/msg/detection.h>
#include <armada/msg/fleet.h>
#include <armada/msg/perception.h>
#include <armada/msg/sim.h>

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace armada::operator_app {

struct IndexPoint {
    std::uint32_t step = 0;
    double index = 0.0;
};

struct RobotView {
    std::string robot_id;
    std::optional<msg::RobotState> state;
    std::vector<IndexPoint> curve;           // λ over the robot's current episode (latest segment wins a step)
    std::optional<double> threshold;         // Λ of the latest evaluation
    std::optional<msg::FailureAlert> alert;  // of the current episode
    std::uint32_t curve_episode = 0;
};

struct QueueEntry {
    std::string robot_id;
    msg::RequestReason reason = msg::REASON_FLOAT_ALERT;
    std::int64_t enqueued_ns = 0;
    double index = 0.0;
    double threshold = 0.0;
};

struct FleetSnapshot {
    std::vector<RobotView> robots;  // by robot id
    std::vector<QueueEntry> queue;  // oldest first
    std::optional<msg::DispatchStatus> dispatcher;
    std::optional<msg::Observation> session_view;  // the session robot's latest frames
    std::optional<msg::RewindReference> session_reference;
    std::optional<msg::SimState> session_sim;
};

class FleetModel {
public:
    void on_state(const msg::RobotState& s);
    void on_index(const msg::FloatIndex& i);
    void on_alert(const msg::FailureAlert& a);
    void on_request(const msg::InterventionRequest& r, bool alive);
    void on_dispatch_status(const msg::DispatchStatus& s);
    void on_observation(const msg::Observation& o);
    void on_reference(const msg::RewindReference& r);
    void on_sim_state(const msg::SimState& s);
    // Only this robot's frames are kept (decoding every robot's would waste the workstation).
    void set_session_robot(const std::string& robot_id);

    FleetSnapshot snapshot() const;
    // What the command stream needs 50 times a second, without copying the fleet.
    std::optional<msg::RobotState> robot_state(const std::string& robot_id) const;
    std::optional<msg::SimState> session_scene() const;

private:
    RobotView& robot(const std::string& id);

    mutable std::mutex mutex_;
    std::map<std::string, RobotView> robots_;
    std::map<std::string, QueueEntry> queue_;
    std::optional<msg::DispatchStatus> dispatcher_;
    std::string session_robot_;
    std::optional<msg::Observation> session_view_;
    std::map<std::string, msg::RewindReference> references_;
    std::optional<msg::SimState> session_sim_;
};

}  // namespace armada::operator_app
