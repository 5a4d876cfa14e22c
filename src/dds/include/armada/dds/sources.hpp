#pragma once

// Who may write what. Every armada process writes in the DDS partition of
// its identity: a robot in "robot/<id>", an operator in "operator/<id>", the
// services in "float", "dispatch" and "record". With DDS Security the
// permissions let an identity publish in its own partition only, so the
// partition a sample came from says who sent it; a sample whose ids claim
// another sender (robot r2 writing r1's request, operator op2 steering as
// op1) is refused by every armada reader. Without security the same check
// catches a misconfigured process, but anyone on the network can choose a
// partition.
//
// A writer in the default partition (a tool or a bridge that sets none) is
// accepted without DDS Security; with it no identity may publish there, and
// such a writer is refused. A writer that changes its partitions after it was
// discovered is refused too (Fast DDS 2.9 keeps such a match even where the
// permissions do not allow the new partition).

#include <string>
#include <string_view>
#include <vector>

#include "armada/dds/topics.hpp"

namespace armada::dds {

inline constexpr std::string_view float_partition = "float";
inline constexpr std::string_view dispatch_partition = "dispatch";
inline constexpr std::string_view record_partition = "record";

inline std::string robot_partition(std::string_view robot_id) {
    return "robot/" + std::string(robot_id);
}
inline std::string operator_partition(std::string_view operator_id) {
    return "operator/" + std::string(operator_id);
}

// The partitions a rightful writer of `sample` is in (any one of them;
// any_operator for any operator).
std::vector<std::string> rightful_partitions(const msg::Observation& sample);
std::vector<std::string> rightful_partitions(const msg::PolicyEmbedding& sample);
std::vector<std::string> rightful_partitions(const msg::RewindReference& sample);
std::vector<std::string> rightful_partitions(const msg::FloatIndex& sample);
std::vector<std::string> rightful_partitions(const msg::FailureAlert& sample);
std::vector<std::string> rightful_partitions(const msg::ThresholdState& sample);
std::vector<std::string> rightful_partitions(const msg::DetectorStatus& sample);
std::vector<std::string> rightful_partitions(const msg::InterventionRequest& sample);
std::vector<std::string> rightful_partitions(const msg::OperatorStatus& sample);
std::vector<std::string> rightful_partitions(const msg::Assignment& sample);
std::vector<std::string> rightful_partitions(const msg::AssignmentAck& sample);
std::vector<std::string> rightful_partitions(const msg::DispatchStatus& sample);
std::vector<std::string> rightful_partitions(const msg::TeleopCommand& sample);
std::vector<std::string> rightful_partitions(const msg::RobotState& sample);
std::vector<std::string> rightful_partitions(const msg::EpisodeEvent& sample);
std::vector<std::string> rightful_partitions(const msg::ServiceStatus& sample);
std::vector<std::string> rightful_partitions(const msg::SimState& sample);
std::vector<std::string> rightful_partitions(const msg::PolicyAction& sample);
std::vector<std::string> rightful_partitions(const msg::ArmState& sample);
std::vector<std::string> rightful_partitions(const msg::CameraFrames& sample);
std::vector<std::string> rightful_partitions(const msg::ArmCommand& sample);

// Any operator's partition, where a rightful sender may be any operator.
inline constexpr std::string_view any_operator = "operator/*";

// True when a writer in `writer_partitions` may write what `rightful` allows:
// exactly one partition that is a rightful one, or the default partition
// while it is trusted (not under DDS Security).
bool is_rightful(const std::vector<std::string>& writer_partitions, const std::vector<std::string>& rightful,
                 bool default_trusted = true);

template <class T>
bool from_rightful_writer(const T& sample, const std::vector<std::string>& writer_partitions) {
    return is_rightful(writer_partitions, rightful_partitions(sample));
}

}  // namespace armada::dds
