#include "armada/dds/example_samples.hpp"

#include <fmt/format.h>

namespace armada::dds {

namespace {

std::string robot_name(std::uint32_t seed) {
    return fmt::format("robot_{}", seed);
}

msg::EpisodeRef episode_ref(std::uint32_t seed) {
    msg::EpisodeRef ref;
    ref.task(fmt::format("task_{}", seed % 3));
    ref.policy_version(fmt::format("v{}", seed % 5));
    ref.episode(seed * 7 + 1);
    return ref;
}

msg::EePose pose(std::uint32_t seed) {
    msg::EePose p;
    for (std::size_t i = 0; i < 3; ++i) {
        p.position()[i] = 0.1 * static_cast<double>(seed + i);
    }
    for (std::size_t i = 0; i < 6; ++i) {
        p.rot6d()[i] = (i == 0 || i == 4) ? 1.0 : 0.01 * static_cast<double>(seed % 7);
    }
    return p;
}

msg::CompressedImage image(std::uint32_t seed, std::size_t bytes) {
    msg::CompressedImage img;
    img.width(96);
    img.height(96);
    img.format("jpeg");
    std::vector<std::uint8_t> data(bytes);
    for (std::size_t i = 0; i < bytes; ++i) {
        data[i] = static_cast<std::uint8_t>((seed * 31 + i) & 0xff);
    }
    img.data(std::move(data));
    return img;
}

std::int64_t stamp(std::uint32_t seed) {
    return 1'700'000'000'000'000'000LL + seed;
}

}  // namespace

template <>
msg::Observation example_sample<msg::Observation>(std::uint32_t seed) {
    msg::Observation s;
    s.robot_id(robot_name(seed));
    s.episode(episode_ref(seed));
    s.step(seed + 3);
    s.stamp_ns(stamp(seed));
    s.ee_pose(pose(seed));
    s.gripper(0.5F);
    s.side_cam(image(seed, 3000));
    s.wrist_cam(image(seed + 1, 2000));
    return s;
}

template <>
msg::PolicyEmbedding example_sample<msg::PolicyEmbedding>(std::uint32_t seed) {
    msg::PolicyEmbedding s;
    s.robot_id(robot_name(seed));
    s.episode(episode_ref(seed));
    s.segment(seed % 3);
    s.step(seed + 1);
    s.human_control(seed % 2 == 1);
    s.stamp_ns(stamp(seed));
    std::vector<float> embedding(64);
    for (std::size_t i = 0; i < embedding.size(); ++i) {
        embedding[i] = static_cast<float>(seed) * 0.5F + static_cast<float>(i) * 0.25F;
    }
    s.embedding(std::move(embedding));
    std::vector<float> actions(2 * 2 * 4);  // 2 chunks of 2 actions of 4 values
    for (std::size_t i = 0; i < actions.size(); ++i) {
        actions[i] = static_cast<float>(seed) * 0.01F + static_cast<float>(i) * 0.001F;
    }
    s.action_samples(std::move(actions));
    s.action_sample_count(2);
    s.action_horizon(2);
    s.action_dim(4);
    return s;
}

template <>
msg::RewindReference example_sample<msg::RewindReference>(std::uint32_t seed) {
    msg::RewindReference s;
    s.robot_id(robot_name(seed));
    s.episode(episode_ref(seed));
    s.segment(seed % 4 + 1);
    s.rewind_step(seed + 2);
    s.alert_step(seed + 9);
    s.ee_pose(pose(seed + 1));
    s.gripper(1.0F);
    s.side_cam(image(seed + 2, 2500));
    s.wrist_cam(image(seed + 3, 1500));
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::FloatIndex example_sample<msg::FloatIndex>(std::uint32_t seed) {
    msg::FloatIndex s;
    s.robot_id(robot_name(seed));
    s.episode(episode_ref(seed));
    s.segment(seed % 2);
    s.step(seed + 10);
    s.detector("float");
    s.index(0.25 + seed);
    s.has_threshold(true);
    s.threshold(0.5 + seed);
    s.best_expert(static_cast<std::int32_t>(seed % 4));
    s.skipped_evaluations(seed);
    s.stamp_ns(stamp(seed));
    s.latency_us(1500 + seed);
    return s;
}

template <>
msg::FailureAlert example_sample<msg::FailureAlert>(std::uint32_t seed) {
    msg::FailureAlert s;
    s.robot_id(robot_name(seed));
    s.episode(episode_ref(seed));
    s.segment(seed % 4);
    s.step(seed + 40);
    s.detector("float");
    s.index(0.75 + seed);
    s.threshold(0.5 + seed);
    s.rewind_step(seed + 12);
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::ThresholdState example_sample<msg::ThresholdState>(std::uint32_t seed) {
    msg::ThresholdState s;
    s.task(fmt::format("task_{}", seed % 3));
    s.policy_version(fmt::format("v{}", seed));
    s.detector("float");
    s.delta(10.0 + seed);
    s.has_threshold(true);
    s.threshold(0.42 + seed);
    s.calibration_count(seed + 5);
    s.inherited_from("v0");
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::DetectorStatus example_sample<msg::DetectorStatus>(std::uint32_t seed) {
    msg::DetectorStatus s;
    s.robot_id(robot_name(seed));
    s.detector("float");
    s.service_id(fmt::format("float_{}", seed));
    s.episode(episode_ref(seed));
    s.segment(seed % 2);
    s.step(seed + 20);
    s.evaluated_step(seed + 19);
    s.index(0.3 + seed);
    s.has_threshold(true);
    s.threshold(0.6 + seed);
    s.alerted(seed % 2 == 0);
    s.evaluations(seed + 100);
    s.skipped_evaluations(seed + 2);
    s.latency_p50_ms(1.5F);
    s.latency_p90_ms(2.5F);
    s.latency_p99_ms(4.0F);
    msg::InputProblemCounts problems;
    problems.wrong_dimension(seed);
    problems.invalid_values(seed + 1);
    problems.step_backwards(seed + 2);
    problems.step_repeated(seed + 3);
    problems.step_gap(seed + 4);
    problems.too_long(seed + 5);
    problems.ended_episode(seed + 6);
    problems.stale_segment(seed + 7);
    problems.no_library(seed + 8);
    problems.queue_overflow(seed + 9);
    s.problems(problems);
    s.last_problem("step 7 repeated");
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::InterventionRequest example_sample<msg::InterventionRequest>(std::uint32_t seed) {
    msg::InterventionRequest s;
    s.robot_id(robot_name(seed));
    s.request_id(fmt::format("req_{}", seed));
    s.episode(episode_ref(seed));
    s.step(seed + 40);
    s.reason(msg::REASON_FLOAT_ALERT);
    s.index(0.75 + seed);
    s.threshold(0.5 + seed);
    s.rewind_step(seed + 12);
    s.enqueued_ns(stamp(seed));
    s.priority(1.5);
    s.withdrawn(seed % 2 == 1);
    return s;
}

template <>
msg::OperatorStatus example_sample<msg::OperatorStatus>(std::uint32_t seed) {
    msg::OperatorStatus s;
    s.operator_id(fmt::format("operator_{}", seed));
    s.state(msg::OPERATOR_BUSY);
    s.robot_id(robot_name(seed));
    s.assignment_id(fmt::format("assignment_{}", seed));
    s.task_count(2);
    s.tasks()[0].name("task_0");
    s.tasks()[1].name("task_1");
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::Assignment example_sample<msg::Assignment>(std::uint32_t seed) {
    msg::Assignment s;
    s.robot_id(robot_name(seed));
    s.assignment_id(fmt::format("asg_{}", seed));
    s.request_id(fmt::format("req_{}", seed));
    s.episode(episode_ref(seed));
    s.operator_id(fmt::format("operator_{}", seed));
    s.dispatcher_id("dispatch");
    s.state(msg::ASSIGNMENT_ACTIVE);
    s.assigned_ns(stamp(seed));
    s.stamp_ns(stamp(seed) + 1);
    return s;
}

template <>
msg::AssignmentAck example_sample<msg::AssignmentAck>(std::uint32_t seed) {
    msg::AssignmentAck s;
    s.robot_id(robot_name(seed));
    s.party(msg::ACK_FROM_OPERATOR);
    s.assignment_id(fmt::format("asg_{}", seed));
    s.sender_id(fmt::format("operator_{}", seed));
    s.accepted(true);
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::DispatchStatus example_sample<msg::DispatchStatus>(std::uint32_t seed) {
    msg::DispatchStatus s;
    s.dispatcher_id(fmt::format("dispatch_{}", seed));
    s.role(msg::DISPATCHER_STANDBY);
    s.policy("fifo");
    s.queue_length(seed + 1);
    s.offered(seed + 2);
    s.active(seed + 3);
    s.operators_idle(seed + 4);
    s.operators_busy(seed + 5);
    s.operators_offline(seed + 6);
    s.served(seed + 7);
    s.reassignments(seed + 8);
    s.rejected_requests(seed + 9);
    s.wait_p50_ms(12.5F);
    s.wait_p99_ms(80.0F);
    s.occupancy(0.75F);
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::TeleopCommand example_sample<msg::TeleopCommand>(std::uint32_t seed) {
    msg::TeleopCommand s;
    s.robot_id(robot_name(seed));
    s.operator_id(fmt::format("operator_{}", seed));
    s.assignment_id(fmt::format("asg_{}", seed));
    s.seq(seed * 100ULL);
    s.stamp_ns(stamp(seed));
    s.target(pose(seed));
    s.gripper(1.0F);
    s.clutch(true);
    return s;
}

template <>
msg::RobotState example_sample<msg::RobotState>(std::uint32_t seed) {
    msg::RobotState s;
    s.robot_id(robot_name(seed));
    s.episode(episode_ref(seed));
    s.segment(seed % 3 + 1);
    s.step(seed + 2);
    s.mode(msg::MODE_TELEOP);
    s.ee_pose(pose(seed));
    s.gripper(0.25F);
    for (std::size_t i = 0; i < 6; ++i) {
        s.wrench()[i] = 0.5 * static_cast<double>(i + seed);
    }
    s.operator_id(fmt::format("operator_{}", seed));
    s.rewind_step(seed);
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::EpisodeEvent example_sample<msg::EpisodeEvent>(std::uint32_t seed) {
    msg::EpisodeEvent s;
    s.robot_id(robot_name(seed));
    s.event_id(fmt::format("evt_{}", seed));
    s.episode(episode_ref(seed));
    s.kind(msg::EVENT_VERDICT);
    s.verdict(msg::VERDICT_FALSE_ALARM);
    s.step(seed + 40);
    s.source_id(fmt::format("operator_{}", seed));
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::ServiceStatus example_sample<msg::ServiceStatus>(std::uint32_t seed) {
    msg::ServiceStatus s;
    s.service_id(fmt::format("float_{}", seed));
    s.kind("float");
    s.host("localhost");
    s.pid(1000 + seed);
    s.state(msg::SERVICE_RUNNING);
    s.message("all good");
    s.heartbeat_count(seed);
    s.started_ns(stamp(seed));
    s.stamp_ns(stamp(seed) + 1000);
    return s;
}

template <>
msg::SimState example_sample<msg::SimState>(std::uint32_t seed) {
    msg::SimState s;
    s.robot_id(robot_name(seed));
    s.episode(episode_ref(seed));
    s.step(seed + 4);
    s.task(static_cast<std::uint16_t>(seed % 2));
    s.ee({0.01 * seed, -0.2, 0.3});
    s.ee_yaw(0.1);
    s.gripper(0.5);
    s.held(seed % 2 == 0 ? 0 : -1);
    s.object_count(3);
    for (std::uint16_t k = 0; k < 3; ++k) {
        msg::SimObject& o = s.objects()[k];
        o.kind(k);
        o.position({0.1 * k, 0.05 * seed, 0.02});
        o.yaw(0.2 * k);
        o.size({0.04, 0.04, 0.04});
        o.upright(k != 2);
    }
    s.task_done(seed % 3 == 0);
    s.failure_step(seed % 3 == 1 ? static_cast<std::int32_t>(seed) : -1);
    s.failure(seed % 3 == 1 ? "slip" : "none");
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::PolicyAction example_sample<msg::PolicyAction>(std::uint32_t seed) {
    msg::PolicyAction s;
    s.robot_id(robot_name(seed));
    s.episode(episode_ref(seed));
    s.segment(seed % 2);
    s.step(seed + 5);
    s.displacement({0.001 * seed, -0.002, 0.003});
    s.gripper(seed % 2 == 0 ? 1.0F : 0.0F);
    s.stamp_ns(stamp(seed));
    return s;
}

template <>
msg::ArmState example_sample<msg::ArmState>(std::uint32_t seed) {
    msg::ArmState s;
    s.robot_id(robot_name(seed));
    s.seq(seed * 11);
    s.stamp_ns(stamp(seed));
    s.ee_pose(pose(seed));
    s.gripper(0.25F);
    s.wrench({1.0, -2.0, 3.0, 0.1, -0.2, 0.3 * seed});
    s.fault(seed % 4 == 3);
    s.fault_reason(seed % 4 == 3 ? "protective stop" : "");
    return s;
}

template <>
msg::CameraFrames example_sample<msg::CameraFrames>(std::uint32_t seed) {
    msg::CameraFrames s;
    s.robot_id(robot_name(seed));
    s.seq(seed * 13);
    s.stamp_ns(stamp(seed));
    s.side_cam(image(seed, 2500));
    s.wrist_cam(image(seed + 1, 1500));
    return s;
}

template <>
msg::ArmCommand example_sample<msg::ArmCommand>(std::uint32_t seed) {
    msg::ArmCommand s;
    s.robot_id(robot_name(seed));
    s.seq(seed * 17);
    s.stamp_ns(stamp(seed));
    s.position({0.1, 0.02 * seed, 0.3});
    s.gripper(0.75F);
    s.period_s(0.1);
    return s;
}

}  // namespace armada::dds
