#include "armada/dds/sources.hpp"

namespace armada::dds {

namespace {

std::vector<std::string> robot_of(const std::string& robot_id) {
    return {robot_partition(robot_id)};
}

std::vector<std::string> service(std::string_view partition) {
    return {std::string(partition)};
}

}  // namespace

bool is_rightful(const std::vector<std::string>& writer_partitions, const std::vector<std::string>& rightful,
                 bool default_trusted) {
    if (writer_partitions.empty() || (writer_partitions.size() == 1 && writer_partitions.front().empty())) {
        return default_trusted;
    }
    if (writer_partitions.size() != 1) {
        return false;
    }
    const std::string& partition = writer_partitions.front();
    if (partition.find_first_of("*?[") != std::string::npos) {
        return false;  // a wildcard would match any reader's partition: no one's identity
    }
    const std::string_view operators = any_operator.substr(0, any_operator.size() - 1);  // "operator/"
    for (const auto& allowed : rightful) {
        if (partition == allowed ||
            (allowed == any_operator && partition.starts_with(operators) && partition.size() > operators.size())) {
            return true;
        }
    }
    return false;
}

std::vector<std::string> rightful_partitions(const msg::Observation& s) {
    return robot_of(s.robot_id().to_string());
}
std::vector<std::string> rightful_partitions(const msg::PolicyEmbedding& s) {
    return robot_of(s.robot_id().to_string());
}
std::vector<std::string> rightful_partitions(const msg::RewindReference& s) {
    return robot_of(s.robot_id().to_string());
}
std::vector<std::string> rightful_partitions(const msg::FloatIndex&) {
    return service(float_partition);
}
std::vector<std::string> rightful_partitions(const msg::FailureAlert&) {
    return {std::string(float_partition), std::string(any_operator)};  // FLOAT, or a person supervising
}
std::vector<std::string> rightful_partitions(const msg::ThresholdState&) {
    return service(float_partition);
}
std::vector<std::string> rightful_partitions(const msg::DetectorStatus&) {
    return service(float_partition);
}
std::vector<std::string> rightful_partitions(const msg::InterventionRequest& s) {
    return robot_of(s.robot_id().to_string());
}
std::vector<std::string> rightful_partitions(const msg::OperatorStatus& s) {
    return {operator_partition(s.operator_id().to_string())};
}
std::vector<std::string> rightful_partitions(const msg::Assignment&) {
    return service(dispatch_partition);
}
std::vector<std::string> rightful_partitions(const msg::AssignmentAck& s) {
    // A robot acknowledges for itself; an operator in its own name.
    return {s.party() == msg::ACK_FROM_ROBOT ? robot_partition(s.robot_id().to_string())
                                             : operator_partition(s.sender_id().to_string())};
}
std::vector<std::string> rightful_partitions(const msg::DispatchStatus&) {
    return service(dispatch_partition);
}
std::vector<std::string> rightful_partitions(const msg::TeleopCommand& s) {
    return {operator_partition(s.operator_id().to_string())};
}
std::vector<std::string> rightful_partitions(const msg::RobotState& s) {
    return robot_of(s.robot_id().to_string());
}
std::vector<std::string> rightful_partitions(const msg::EpisodeEvent& s) {
    // The robot's own events, or an operator's or reviewer's under its own id.
    return {robot_partition(s.robot_id().to_string()), operator_partition(s.source_id().to_string())};
}
std::vector<std::string> rightful_partitions(const msg::ServiceStatus& s) {
    return {s.kind().to_string(), s.kind().to_string() + "/" + s.service_id().to_string()};
}
std::vector<std::string> rightful_partitions(const msg::SimState& s) {
    return robot_of(s.robot_id().to_string());
}
std::vector<std::string> rightful_partitions(const msg::PolicyAction& s) {
    return robot_of(s.robot_id().to_string());
}
std::vector<std::string> rightful_partitions(const msg::ArmState& s) {
    return robot_of(s.robot_id().to_string());
}
std::vector<std::string> rightful_partitions(const msg::CameraFrames& s) {
    return robot_of(s.robot_id().to_string());
}
std::vector<std::string> rightful_partitions(const msg::ArmCommand& s) {
    return robot_of(s.robot_id().to_string());
}

}  // namespace armada::dds
