#pragma once

// The armada topic catalogue: for every message type its topic name and the
// QoS profile pair in config/qos.xml ("<profile>.writer", "<profile>.reader").
// docs/topics.md explains keys and QoS.

#include <string>
#include <string_view>
#include <vector>

#include <armada/msg/controlPubSubTypes.h>
#include <armada/msg/detectionPubSubTypes.h>
#include <armada/msg/driverPubSubTypes.h>
#include <armada/msg/episodePubSubTypes.h>
#include <armada/msg/fleetPubSubTypes.h>
#include <armada/msg/healthPubSubTypes.h>
#include <armada/msg/perceptionPubSubTypes.h>
#include <armada/msg/simPubSubTypes.h>

namespace armada::dds {

template <class T>
struct TopicTraits;

#define ARMADA_DDS_TOPIC(Type, short_name)                             \
    template <>                                                        \
    struct TopicTraits<msg::Type> {                                    \
        using PubSubType = msg::Type##PubSubType;                      \
        static constexpr std::string_view name = "armada/" short_name; \
        static constexpr std::string_view profile = short_name;        \
    }

ARMADA_DDS_TOPIC(Observation, "observation");
ARMADA_DDS_TOPIC(PolicyEmbedding, "policy_embedding");
ARMADA_DDS_TOPIC(RewindReference, "rewind_reference");
ARMADA_DDS_TOPIC(FloatIndex, "float_index");
ARMADA_DDS_TOPIC(FailureAlert, "failure_alert");
ARMADA_DDS_TOPIC(ThresholdState, "threshold_state");
ARMADA_DDS_TOPIC(DetectorStatus, "detector_status");
ARMADA_DDS_TOPIC(InterventionRequest, "intervention_request");
ARMADA_DDS_TOPIC(OperatorStatus, "operator_status");
ARMADA_DDS_TOPIC(Assignment, "assignment");
ARMADA_DDS_TOPIC(AssignmentAck, "assignment_ack");
ARMADA_DDS_TOPIC(DispatchStatus, "dispatch_status");
ARMADA_DDS_TOPIC(TeleopCommand, "teleop_command");
ARMADA_DDS_TOPIC(RobotState, "robot_state");
ARMADA_DDS_TOPIC(EpisodeEvent, "episode_event");
ARMADA_DDS_TOPIC(ServiceStatus, "service_status");
ARMADA_DDS_TOPIC(SimState, "sim_state");
ARMADA_DDS_TOPIC(PolicyAction, "policy_action");
ARMADA_DDS_TOPIC(ArmState, "arm_state");
ARMADA_DDS_TOPIC(CameraFrames, "camera_frames");
ARMADA_DDS_TOPIC(ArmCommand, "arm_command");

#undef ARMADA_DDS_TOPIC

// Calls f.template operator()<T>() for every topic type, in catalogue order.
template <class F>
void for_each_topic_type(F&& f) {
    f.template operator()<msg::Observation>();
    f.template operator()<msg::PolicyEmbedding>();
    f.template operator()<msg::RewindReference>();
    f.template operator()<msg::FloatIndex>();
    f.template operator()<msg::FailureAlert>();
    f.template operator()<msg::ThresholdState>();
    f.template operator()<msg::DetectorStatus>();
    f.template operator()<msg::InterventionRequest>();
    f.template operator()<msg::OperatorStatus>();
    f.template operator()<msg::Assignment>();
    f.template operator()<msg::AssignmentAck>();
    f.template operator()<msg::DispatchStatus>();
    f.template operator()<msg::TeleopCommand>();
    f.template operator()<msg::RobotState>();
    f.template operator()<msg::EpisodeEvent>();
    f.template operator()<msg::ServiceStatus>();
    f.template operator()<msg::SimState>();
    f.template operator()<msg::PolicyAction>();
    f.template operator()<msg::ArmState>();
    f.template operator()<msg::CameraFrames>();
    f.template operator()<msg::ArmCommand>();
}

struct TopicInfo {
    std::string name;       // e.g. "armada/policy_embedding"
    std::string type_name;  // DDS type name, e.g. "armada::msg::PolicyEmbedding"
    std::string profile;    // QoS profile stem in qos.xml
    unsigned max_serialized_bytes = 0;
};

const std::vector<TopicInfo>& topic_catalogue();

}  // namespace armada::dds
