#include "armada/robot/rollout.hpp"

#include "armada/dds/episodes.hpp"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace armada::robot {

namespace {

msg::EePose to_message(const ArmState& arm) {
    msg::EePose pose;
    for (std::size_t i = 0; i < 3; ++i) {
        pose.position()[i] = arm.position[static_cast<Eigen::Index>(i)];
    }
    for (std::size_t i = 0; i < 6; ++i) {
        pose.rot6d()[i] = arm.rot6d[i];
    }
    return pose;
}

std::array<double, 9> pose_array(const ArmState& arm) {
    return {arm.position.x(), arm.position.y(), arm.position.z(), arm.rot6d[0], arm.rot6d[1],
            arm.rot6d[2],     arm.rot6d[3],     arm.rot6d[4],     arm.rot6d[5]};
}

msg::CompressedImage compressed(const cv::Mat& image, const std::vector<std::uint8_t>& jpeg) {
    msg::CompressedImage out;
    out.width(static_cast<std::uint16_t>(image.cols));
    out.height(static_cast<std::uint16_t>(image.rows));
    out.format("jpeg");
    out.data(jpeg);
    return out;
}

bool finite(const msg::TeleopCommand& c) {
    for (double v : c.target().position()) {
        if (!std::isfinite(v)) return false;
    }
    for (double v : c.target().rot6d()) {
        if (!std::isfinite(v)) return false;
    }
    return std::isfinite(c.gripper());
}

double seconds(std::int64_t ns) { return static_cast<double>(ns) / 1e9; }

}  // namespace

const char* mode_name(Mode mode) {
    switch (mode) {
        case Mode::idle: return "idle";
        case Mode::policy: return "policy";
        case Mode::rewinding: return "rewinding";
        case Mode::waiting_for_operator: return "waiting_for_operator";
        case Mode::scene_reset: return "scene_reset";
        case Mode::teleop: return "teleop";
        case Mode::holding: return "holding";
        case Mode::finished: return "finished";
    }
    return "idle";
}

const char* hold_reason_name(HoldReason reason) {
    switch (reason) {
        case HoldReason::none: return "none";
        case HoldReason::command_deadline: return "command_deadline";
        case HoldReason::operator_lost: return "operator_lost";
        case HoldReason::step_cap: return "step_cap";
    }
    return "none";
}

msg::RobotMode to_message(Mode mode) {
    switch (mode) {
        case Mode::idle: return msg::MODE_IDLE;
        case Mode::policy: return msg::MODE_POLICY;
        case Mode::rewinding: return msg::MODE_REWINDING;
        case Mode::waiting_for_operator: return msg::MODE_WAITING_FOR_OPERATOR;
        case Mode::scene_reset: return msg::MODE_SCENE_RESET;
        case Mode::teleop: return msg::MODE_TELEOP;
        case Mode::holding: return msg::MODE_HOLDING;
        case Mode::finished: return msg::MODE_EPISODE_DONE;
    }
    return msg::MODE_IDLE;
}

Rollout::Rollout(RolloutSettings settings, RobotBackend& backend, Policy& policy)
    : settings_(std::move(settings)),
      motion_dt_(backend.step_duration_s().value_or(settings_.control_period_s)),
      backend_(backend), policy_(policy), next_episode_(settings_.first_episode),
      session_(settings_.robot_id, settings_.request_prefix.empty() ? settings_.robot_id : settings_.request_prefix) {
    const ArmLimits limits = backend_.limits();
    // The node's workspace within the arm's own.
    settings_.workspace_min = settings_.workspace_min.cwiseMax(limits.workspace_min);
    settings_.workspace_max = settings_.workspace_max.cwiseMin(limits.workspace_max);
}

RolloutOutputs Rollout::take_outputs() {
    RolloutOutputs taken = std::move(out_);
    out_ = RolloutOutputs{};
    taken.queue = session_.take_outputs();
    return taken;
}

// ---------------------------------------------------------------- the loop

void Rollout::tick(std::int64_t now) {
    switch (mode_) {
        case Mode::idle:
            if (now >= next_start_ns_) {
                start_episode(now);
            }
            break;
        case Mode::policy:
            policy_step(now);
            break;
        case Mode::rewinding:
            rewind_step(now);
            break;
        case Mode::teleop:
            teleop_step(now);
            break;
        case Mode::holding:
            if (hold_ == HoldReason::command_deadline && now - holding_since_ns_ > settings_.reassign_after_ns) {
                spdlog::warn("robot '{}': no commands from operator '{}' for {:.1f} s; asking for another operator",
                             settings_.robot_id, session_.operator_id(), seconds(now - holding_since_ns_));
                store_event({{"kind", "gave_up"}, {"operator_id", session_.operator_id()}, {"step", step_}});
                session_.give_up();
                apply_session_events(now);  // holds for the next operator
            }
            hold_still();
            break;
        case Mode::waiting_for_operator:
        case Mode::scene_reset:
            hold_still();
            break;
        case Mode::finished:
            break;
    }
    if (mode_ != Mode::finished) {
        if (!out_.observation) {
            (void)observe(now);  // the live view for the operator, also while not stepping
        }
        publish_state(now);
    }
}

void Rollout::start_episode(std::int64_t now) {
    const std::uint32_t number = next_episode_++;
    if (auto started = backend_.start_episode(number); !started) {
        spdlog::error("robot '{}': cannot start episode {}: {}", settings_.robot_id, number,
                      started.error().message);
        next_start_ns_ = now + 1'000'000'000;
        return;
    }
    policy_.start_episode(number);
    ref_.task(settings_.task);
    ref_.policy_version(settings_.policy_version);
    ref_.episode(number);
    segment_ = 0;
    step_ = 0;
    episode_started_ns_ = now;
    poses_.assign(1, backend_.state());
    frames_.clear();
    human_floor_ = 0;
    policy_only_ = true;
    intervention_steps_ = 0;
    alerts_ = nlohmann::json::array();
    policy_would_succeed_.reset();
    alert_counterfactual_.reset();
    alert_.reset();
    scene_reset_done_ = false;
    hold_ = HoldReason::none;
    actions_.assign(1, StepAction{});
    backend_.mark_step(0);
    if (auto frames = observe(now)) {
        frames_.push_back(std::make_shared<const Frames>(*frames));
    }
    store_.reset();
    if (!settings_.data_dir.empty()) {
        auto writer = EpisodeWriter::create(
            settings_.data_dir, settings_.robot_id, number,
            {{"robot_id", settings_.robot_id},
             {"task", settings_.task},
             {"policy_version", settings_.policy_version},
             {"episode", number},
             {"backend", settings_.backend},
             {"max_steps", settings_.max_steps},
             {"control_rate_hz", 1.0 / settings_.control_period_s},
             {"started_ns", now}});
        if (writer) {
            store_.emplace(std::move(writer).value());
            if (!frames_.empty()) {
                StepRecord start;
                start.stamp_ns = now;
                start.pose = pose_array(poses_.front());
                start.gripper = poses_.front().gripper;
                start.scene_features = backend_.scene_features();
                store_result(store_->append_step(std::move(start), frames_.front()->side_jpeg,
                                                 frames_.front()->wrist_jpeg));
            }
        } else {
            store_result(writer.error());
        }
    }
    emit_event(msg::EVENT_EPISODE_START, msg::VERDICT_NONE, now);
    mode_ = Mode::policy;
    spdlog::info("robot '{}': episode {} of {} started", settings_.robot_id, number, settings_.task);
}

void Rollout::policy_step(std::int64_t now) {
    if (step_ >= settings_.max_steps) {
        // Whether the policy failed, and whether FLOAT missed it, is a person's
        // call: a reviewer may judge the ended episode (never the robot itself).
        end_episode(now, msg::END_STEP_CAP, msg::VERDICT_NONE, settings_.robot_id);
        return;
    }
    pending_samples_ = settings_.publish_embeddings ? policy_.sample_actions() : std::nullopt;
    MotionCommand command = policy_.act();
    const ArmState before = backend_.state();
    command.position = clamp_to_workspace(command.position);
    if (auto moved = backend_.move(command); !moved) {
        spdlog::error("robot '{}': {}", settings_.robot_id, moved.error().message);
        return;
    }
    ++step_;
    ++counters_.policy_steps;
    record_step(now, ControlSource::robot, command.position - before.position, command.gripper);
    if (backend_.task_done().value_or(false)) {
        end_episode(now, msg::END_TASK_DONE, msg::VERDICT_SUCCESS, settings_.robot_id);
    }
}

// ---------------------------------------------------------------- alerts and rewinds

void Rollout::on_alert(const msg::FailureAlert& alert, std::int64_t now) {
    if (mode_ != Mode::policy || !dds::same_episode(alert.episode(), ref_) || alert.segment() != segment_ ||
        static_cast<int>(alert.step()) > step_) {
        ++counters_.ignored_alerts;
        return;
    }
    ++counters_.alerts;
    alert_ = alert;
    alert_received_ns_ = now;
    // Never through a human's steps, never past the present.
    rewind_target_ = std::clamp(static_cast<int>(alert.rewind_step()), human_floor_, step_);
    alert_counterfactual_ = policy_.would_succeed(settings_.max_steps - step_);
    if (!policy_would_succeed_) {
        policy_would_succeed_ = alert_counterfactual_;
    }
    nlohmann::json record{{"kind", "alert"},
                          {"step", alert.step()},
                          {"segment", alert.segment()},
                          {"detector", alert.detector().to_string()},
                          {"index", alert.index()},
                          {"threshold", alert.threshold()},
                          {"rewind_step", rewind_target_},
                          {"robot_step", step_},
                          {"alert_stamp_ns", alert.stamp_ns()},
                          {"received_ns", now}};
    alerts_.push_back(record);
    store_event(record);
    spdlog::info("robot '{}': {} alert at step {} (index {:.4f} > {:.4f}); rewinding from step {} "
                 "to {}",
                 settings_.robot_id, alert.detector().to_string(), alert.step(), alert.index(), alert.threshold(), step_,
                 rewind_target_);
    // The recorded trajectory backwards: the pose after step t-1, t-2, ..., t*.
    rewind_path_.clear();
    rewind_grippers_.clear();
    for (int t = step_ - 1; t >= rewind_target_; --t) {
        rewind_path_.push_back(poses_[static_cast<std::size_t>(t)].position);
        rewind_grippers_.push_back(poses_[static_cast<std::size_t>(t)].gripper);
    }
    rewind_next_ = 0;
    rewind_point_ = backend_.state().position;
    rewind_speed_ = 0.0;
    rewind_distance_ = 0.0;
    rewind_started_ns_ = now;
    mode_ = Mode::rewinding;
}

void Rollout::rewind_step(std::int64_t now) {
    const double dt = motion_dt_;
    const double accel = settings_.rewind_max_accel_mps2;
    double remaining = 0.0;
    Vec3 from = rewind_point_;
    for (std::size_t k = rewind_next_; k < rewind_path_.size(); ++k) {
        remaining += (rewind_path_[k] - from).norm();
        from = rewind_path_[k];
    }
    // Trapezoidal speed along the path: accelerate, cruise, brake to stop at t*.
    rewind_speed_ = std::min({settings_.rewind_max_speed_mps, rewind_speed_ + accel * dt,
                              std::max(std::sqrt(2.0 * accel * remaining), accel * dt)});
    double budget = rewind_speed_ * dt;
    double gripper = rewind_grippers_.empty() ? backend_.state().gripper : rewind_grippers_[0];
    while (budget > 0.0 && rewind_next_ < rewind_path_.size()) {
        const Vec3 to_next = rewind_path_[rewind_next_] - rewind_point_;
        const double length = to_next.norm();
        gripper = rewind_grippers_[rewind_next_];
        if (length <= budget) {
            rewind_point_ = rewind_path_[rewind_next_];
            budget -= length;
            ++rewind_next_;
        } else {
            rewind_point_ += to_next * (budget / length);
            budget = 0.0;
        }
    }
    const Vec3 before = backend_.state().position;
    if (auto moved = backend_.move({rewind_point_, gripper}); !moved) {
        spdlog::error("robot '{}': rewind: {}", settings_.robot_id, moved.error().message);
        return;
    }
    rewind_distance_ += (backend_.state().position - before).norm();
    constexpr double arrived_m = 1e-4;
    const Vec3 target = poses_[static_cast<std::size_t>(rewind_target_)].position;
    if (rewind_next_ == rewind_path_.size() && (backend_.state().position - target).norm() < arrived_m) {
        finish_rewind(now);
    }
}

void Rollout::finish_rewind(std::int64_t now) {
    const int rewound_from = step_;
    // An alert that asks for no rewind (a supervisor's, at the present step) rewinds nothing.
    const bool rewound = rewound_from > rewind_target_;
    if (rewound) {
        store_event({{"kind", "rewind"},
                     {"from", rewound_from},
                     {"to", rewind_target_},
                     {"distance_m", rewind_distance_},
                     {"duration_s", seconds(now - rewind_started_ns_)},
                     {"pose", pose_array(backend_.state())}});
    }
    // The steps after t* leave the episode; the next one is t* + 1 of a new segment.
    poses_.resize(static_cast<std::size_t>(rewind_target_) + 1);
    actions_.resize(static_cast<std::size_t>(rewind_target_) + 1);
    if (frames_.size() > static_cast<std::size_t>(rewind_target_) + 1) {
        frames_.resize(static_cast<std::size_t>(rewind_target_) + 1);
    }
    step_ = rewind_target_;
    ++segment_;
    policy_only_ = false;
    if (rewound) emit_event(msg::EVENT_REWIND_DONE, msg::VERDICT_NONE, now);

    msg::RewindReference reference;
    reference.robot_id(settings_.robot_id);
    reference.episode(ref_);
    reference.segment(segment_);
    reference.rewind_step(static_cast<std::uint32_t>(rewind_target_));
    reference.alert_step(alert_ ? alert_->step() : 0);
    reference.ee_pose(to_message(poses_.back()));
    reference.gripper(static_cast<float>(poses_.back().gripper));
    if (static_cast<std::size_t>(rewind_target_) < frames_.size() && frames_[rewind_target_]) {
        const Frames& f = *frames_[static_cast<std::size_t>(rewind_target_)];
        reference.side_cam(compressed(f.images.side, f.side_jpeg));
        reference.wrist_cam(compressed(f.images.wrist, f.wrist_jpeg));
    }
    reference.stamp_ns(now);
    out_.reference = std::move(reference);

    fleet::RequestSpec request;
    request.episode = ref_;
    request.step = alert_ ? alert_->step() : static_cast<std::uint32_t>(rewound_from);
    request.reason = msg::REASON_FLOAT_ALERT;
    request.index = alert_ ? alert_->index() : 0.0;
    request.threshold = alert_ ? alert_->threshold() : 0.0;
    request.rewind_step = static_cast<std::uint32_t>(rewind_target_);
    session_.request(request, now);
    scene_reset_done_ = false;
    mode_ = Mode::waiting_for_operator;
    spdlog::info("robot '{}': rewound {:.3f} m to step {}; waiting for an operator", settings_.robot_id,
                 rewind_distance_, rewind_target_);
}

// ---------------------------------------------------------------- the operator

bool Rollout::with_operator() const {
    return mode_ == Mode::scene_reset || mode_ == Mode::teleop || mode_ == Mode::holding;
}

void Rollout::on_assignment(const msg::Assignment& assignment, std::int64_t now) {
    session_.on_assignment(assignment, now);
    apply_session_events(now);
}

void Rollout::on_operator_status(const msg::OperatorStatus& status, std::int64_t now) {
    session_.on_operator_status(status);
    apply_session_events(now);
}

void Rollout::on_operator_event(const msg::EpisodeEvent& event, std::int64_t now) {
    if (event.robot_id() != settings_.robot_id) {
        return;
    }
    if (event.kind() == msg::EVENT_VERDICT && dds::verdict_ends_episode(event.verdict()) && unjudged_ &&
        dds::same_episode(event.episode(), unjudged_->ref)) {
        record_review(event);
        return;
    }
    if (event.kind() == msg::EVENT_TAKEOVER_END && session_.session() &&
        event.assignment_id() == session_.session()->assignment_id()) {
        store_event({{"kind", "takeover_end"}, {"operator_id", event.source_id().to_string()}});
    }
    session_.on_operator_event(event);
    apply_session_events(now);
}

void Rollout::apply_session_events(std::int64_t now) {
    using Kind = fleet::RobotSessionEvent::Kind;
    for (const auto& e : session_.take_events()) {
        switch (e.kind) {
            case Kind::started:
                session_started(e.assignment, now);
                break;
            case Kind::taken_over:
                if (mode_ == Mode::scene_reset) {
                    start_teleop(now);
                }
                break;
            case Kind::ended:
                session_ended(e, now);
                break;
            case Kind::operator_lost:
                spdlog::warn("robot '{}': {}; holding, asking again", settings_.robot_id, e.why);
                if (with_operator()) {
                    hold(HoldReason::operator_lost, now);
                }
                break;
            case Kind::requeued:
                spdlog::warn("robot '{}': {}; asking again", settings_.robot_id, e.why);
                store_event({{"kind", "requeued"}, {"assignment_id", e.assignment.assignment_id().to_string()}});
                break;
        }
    }
}

void Rollout::session_started(const msg::Assignment& assignment, std::int64_t now) {
    const bool waiting = mode_ == Mode::waiting_for_operator ||
                         (mode_ == Mode::holding && hold_ == HoldReason::operator_lost);
    if (!waiting) {
        spdlog::warn("robot '{}': assignment {} became active while {}; ignored", settings_.robot_id,
                     assignment.assignment_id().to_string(), mode_name(mode_));
        return;
    }
    const std::string operator_id = assignment.operator_id().to_string();
    store_event({{"kind", "assigned"},
                 {"operator_id", operator_id},
                 {"assignment_id", assignment.assignment_id().to_string()},
                 {"since_alert_s", seconds(now - alert_received_ns_)}});
    if (!scene_reset_done_) {
        // The operator puts the scene back as it was at t* (the simulation restores it).
        backend_.scene_reset(step_);
        scene_reset_done_ = true;
    }
    hold_ = HoldReason::none;
    mode_ = Mode::scene_reset;
    spdlog::info("robot '{}': operator '{}' assigned ({}); scene reset to step {}", settings_.robot_id, operator_id,
                 assignment.assignment_id().to_string(), step_);
    if (session_.taken_over()) {
        start_teleop(now);  // the takeover came before the start
    }
}

void Rollout::session_ended(const fleet::RobotSessionEvent& ended, std::int64_t now) {
    if (!with_operator() && mode_ != Mode::waiting_for_operator) {
        return;
    }
    const msg::Verdict verdict = ended.outcome.verdict();
    const std::string operator_id = ended.assignment.operator_id().to_string();
    if (verdict != msg::VERDICT_NONE) {
        store_event({{"kind", "verdict"}, {"verdict", dds::verdict_name(verdict)}, {"source", operator_id}});
    }
    if (verdict == msg::VERDICT_FALSE_ALARM) {
        continue_policy(now, "false alarm");
    } else if (dds::verdict_ends_episode(verdict)) {
        end_episode(now, msg::END_VERDICT, verdict, operator_id);
    } else if (ended.outcome.handed_back()) {
        continue_policy(now, "handed back");
    } else {
        spdlog::warn("robot '{}': operator '{}' ended the session without a verdict ({}); the policy continues",
                     settings_.robot_id, operator_id, ended.why);
        continue_policy(now, "released without a verdict");
    }
}

void Rollout::start_teleop(std::int64_t now) {
    ++counters_.takeovers;
    policy_only_ = false;
    const ArmState takeover = backend_.state();
    // Commands are displacements from the pose at takeover: no jump at the handover.
    anchor_pose_ = takeover.position;
    anchor_command_ = Vec3::Zero();
    anchored_ = true;
    command_.reset();
    command_at_ns_ = now;  // one deadline to send the first command
    have_seq_ = false;
    hold_ = HoldReason::none;
    mode_ = Mode::teleop;
    store_event({{"kind", "takeover_start"},
                 {"operator_id", session_.operator_id()},
                 {"step", step_},
                 {"since_alert_s", alert_ ? seconds(now - alert_received_ns_) : 0.0},
                 {"pose", pose_array(takeover)}});
    spdlog::info("robot '{}': operator '{}' took over at step {}", settings_.robot_id, session_.operator_id(),
                 step_);
}

void Rollout::continue_policy(std::int64_t now, const char* why) {
    store_event({{"kind", "hand_back"}, {"operator_id", session_.operator_id()}, {"why", why}, {"step", step_}});
    emit_event(msg::EVENT_HAND_BACK, msg::VERDICT_NONE, now);
    hold_ = HoldReason::none;
    alert_.reset();
    mode_ = Mode::policy;
    spdlog::info("robot '{}': {}: the policy continues from step {}", settings_.robot_id, why, step_);
}

void Rollout::hold(HoldReason reason, std::int64_t now) {
    if (mode_ == Mode::holding && hold_ == reason) {
        return;
    }
    mode_ = Mode::holding;
    hold_ = reason;
    holding_since_ns_ = now;
    command_.reset();
    store_event({{"kind", "hold"}, {"reason", hold_reason_name(reason)}, {"step", step_}, {"at_ns", now}});
    spdlog::warn("robot '{}': holding still ({})", settings_.robot_id, hold_reason_name(reason));
}

void Rollout::on_teleop(const msg::TeleopCommand& command, std::int64_t now) {
    TeleopCounters& c = counters_.teleop;
    const bool taking_over =
        mode_ == Mode::teleop || (mode_ == Mode::holding && hold_ == HoldReason::command_deadline);
    if (!taking_over || !session_.session()) {
        ++c.no_takeover;
        return;
    }
    if (!session_.commands_from(command.operator_id().to_string(), command.assignment_id().to_string())) {
        ++c.wrong_sender;
        return;
    }
    if (!finite(command)) {
        ++c.invalid;
        return;
    }
    if (have_seq_ && command.seq() <= last_seq_) {
        ++c.out_of_order;
        return;
    }
    if (now - command.stamp_ns() > settings_.teleop_deadline_ns) {
        ++c.stale;
        return;
    }
    ++c.accepted;
    have_seq_ = true;
    last_seq_ = command.seq();
    command_ = command;
    command_at_ns_ = now;
    if (mode_ == Mode::holding) {
        anchored_ = false;  // commands are back: continue from where the arm holds, no jump
        hold_ = HoldReason::none;
        mode_ = Mode::teleop;
        store_event({{"kind", "commands_resumed"}, {"step", step_}});
    }
}

void Rollout::teleop_step(std::int64_t now) {
    if (now - command_at_ns_ > settings_.teleop_deadline_ns) {
        hold(HoldReason::command_deadline, now);
        hold_still();
        return;
    }
    if (!command_) {
        hold_still();  // the first command is on its way
        return;
    }
    if (step_ >= settings_.max_steps) {
        hold(HoldReason::step_cap, now);
        hold_still();
        return;
    }
    const msg::TeleopCommand& cmd = *command_;
    const Vec3 commanded(cmd.target().position()[0], cmd.target().position()[1], cmd.target().position()[2]);
    if (!cmd.clutch()) {
        anchored_ = false;  // the device moves freely; the arm stays
        hold_still();
        return;
    }
    const ArmState before = backend_.state();
    if (!anchored_) {
        anchor_pose_ = before.position;
        anchor_command_ = commanded;
        anchored_ = true;
    }
    bool clamped = false;
    const Vec3 goal = clamp_to_workspace(anchor_pose_ + (commanded - anchor_command_), &clamped);
    if (clamped) {
        ++counters_.teleop.clamped;
    }
    Vec3 displacement = goal - before.position;
    const double max_step = settings_.teleop_max_speed_mps * motion_dt_;
    if (displacement.norm() > max_step) {
        displacement *= max_step / displacement.norm();
    }
    const double gripper = std::clamp(static_cast<double>(cmd.gripper()), 0.0, 1.0);
    if (auto moved = backend_.move({before.position + displacement, gripper}); !moved) {
        spdlog::error("robot '{}': teleop: {}", settings_.robot_id, moved.error().message);
        return;
    }
    ++step_;
    ++intervention_steps_;
    ++counters_.intervention_steps;
    human_floor_ = step_;
    record_step(now, ControlSource::intervention, displacement, gripper);
}

void Rollout::hold_still() {
    const ArmState arm = backend_.state();
    (void)backend_.move({arm.position, arm.gripper >= 0.5 ? 1.0 : 0.0});
}

// ---------------------------------------------------------------- episode end

msg::GroundTruth Rollout::ground_truth() const {
    msg::GroundTruth truth;
    const auto done = backend_.task_done();
    // From the first alert on, the simulation's counterfactual; before any, the episode itself.
    const std::optional<bool> alone = policy_would_succeed_ ? policy_would_succeed_ : (policy_only_ ? done : std::nullopt);
    if (done && alone) {
        truth.known(true);
        truth.policy_would_succeed(*alone);
        truth.task_done(*done);
    }
    return truth;
}

void Rollout::end_episode(std::int64_t now, msg::EndReason reason, msg::Verdict verdict,
                          const std::string& verdict_source) {
    const msg::GroundTruth truth = ground_truth();
    msg::EpisodeEvent& end = emit_event(msg::EVENT_EPISODE_END, verdict, now);
    end.end_reason(reason);
    end.truth(truth);
    if (verdict != msg::VERDICT_NONE && verdict_source == settings_.robot_id) {
        // The backend's own success check (the simulation's); an operator's verdict went out from the operator.
        emit_event(msg::EVENT_VERDICT, verdict, now);
    }
    session_.withdraw();
    const auto done = backend_.task_done();
    const bool success = verdict == msg::VERDICT_SUCCESS;
    nlohmann::json summary{{"robot_id", settings_.robot_id},
                           {"task", settings_.task},
                           {"policy_version", settings_.policy_version},
                           {"episode", ref_.episode()},
                           {"steps", step_},
                           {"segments", segment_ + 1},
                           {"verdict", dds::verdict_name(verdict)},
                           {"verdict_source", verdict_source},
                           {"policy_only", policy_only_},
                           {"intervention_steps", intervention_steps_},
                           {"alerts", alerts_},
                           {"task_done", done ? nlohmann::json(*done) : nlohmann::json(nullptr)},
                           {"started_ns", episode_started_ns_},
                           {"ended_ns", now},
                           {"ground_truth", backend_.ground_truth()}};
    // Whether the policy alone would have succeeded: at the first alert the
    // simulation plays it out; without an alert the episode itself tells.
    if (truth.known()) {
        summary["policy_would_succeed"] = truth.policy_would_succeed();
    }
    unjudged_.reset();
    if (verdict == msg::VERDICT_NONE) {
        unjudged_ = Unjudged{ref_, store_ ? store_->directory() : std::string(), summary, truth.known()};
    }
    if (store_) {
        store_result(store_->finish(summary));
        store_.reset();
    }
    ++counters_.episodes;
    if (success) {
        ++counters_.successes;
    }
    spdlog::info("robot '{}': episode {} ended at step {}: {} ({}); {} alert(s), {} human step(s)",
                 settings_.robot_id, ref_.episode(), step_, dds::verdict_name(verdict), verdict_source,
                 alerts_.size(), intervention_steps_);
    hold_ = HoldReason::none;
    next_start_ns_ = now + static_cast<std::int64_t>(settings_.pause_between_episodes_s * 1e9);
    const bool all_done = settings_.episodes > 0 &&
                          counters_.episodes >= static_cast<std::uint64_t>(settings_.episodes);
    mode_ = all_done ? Mode::finished : Mode::idle;
}

void Rollout::record_review(const msg::EpisodeEvent& verdict) {
    Unjudged ended = std::move(*unjudged_);
    unjudged_.reset();  // the first verdict judges it
    ++counters_.reviews;
    if (verdict.verdict() == msg::VERDICT_SUCCESS) {
        ++counters_.successes;
    }
    spdlog::info("robot '{}': episode {} reviewed by '{}': {}", settings_.robot_id, ended.ref.episode(),
                 verdict.source_id().to_string(), dds::verdict_name(verdict.verdict()));
    if (ended.directory.empty()) {
        return;
    }
    ended.summary["verdict"] = dds::verdict_name(verdict.verdict());
    ended.summary["verdict_source"] = verdict.source_id().to_string();
    ended.summary["reviewed"] = true;
    store_result(write_episode_summary(ended.directory, ended.summary));
}

void Rollout::stop(std::int64_t now) {
    if (mode_ == Mode::idle || mode_ == Mode::finished) {
        return;
    }
    store_event({{"kind", "stopped"}, {"step", step_}});
    emit_event(msg::EVENT_EPISODE_END, msg::VERDICT_NONE, now).end_reason(msg::END_STOPPED);
    session_.withdraw();
    store_.reset();  // no summary: the episode was interrupted
    mode_ = Mode::finished;
}

// ---------------------------------------------------------------- samples and the store

std::optional<Rollout::Frames> Rollout::observe(std::int64_t now) {
    auto captured = backend_.capture();
    if (!captured) {
        spdlog::error("robot '{}': camera: {}", settings_.robot_id, captured.error().message);
        return std::nullopt;
    }
    Frames frames;
    frames.images = std::move(captured).value();
    const std::vector<int> params{cv::IMWRITE_JPEG_QUALITY, settings_.jpeg_quality};
    cv::imencode(".jpg", frames.images.side, frames.side_jpeg, params);
    cv::imencode(".jpg", frames.images.wrist, frames.wrist_jpeg, params);
    const ArmState arm = backend_.state();
    msg::Observation o;
    o.robot_id(settings_.robot_id);
    o.episode(ref_);
    o.segment(segment_);
    o.step(static_cast<std::uint32_t>(step_));
    o.stamp_ns(now);
    o.ee_pose(to_message(arm));
    o.gripper(static_cast<float>(arm.gripper));
    if (static_cast<std::size_t>(step_) < actions_.size()) {
        o.action(actions_[static_cast<std::size_t>(step_)].action);
        o.action_mode(static_cast<std::uint8_t>(actions_[static_cast<std::size_t>(step_)].source));
    }
    if (frames.side_jpeg.size() <= msg::IMAGE_BYTES_MAX && frames.wrist_jpeg.size() <= msg::IMAGE_BYTES_MAX) {
        o.side_cam(compressed(frames.images.side, frames.side_jpeg));
        o.wrist_cam(compressed(frames.images.wrist, frames.wrist_jpeg));
    }
    out_.observation = std::move(o);
    return frames;
}

void Rollout::record_step(std::int64_t now, ControlSource source, const Vec3& displacement, double gripper) {
    backend_.mark_step(step_);
    actions_.resize(static_cast<std::size_t>(step_));
    actions_.push_back({{displacement.x(), displacement.y(), displacement.z(), gripper}, source});
    const ArmState arm = backend_.state();
    poses_.resize(static_cast<std::size_t>(step_));
    poses_.push_back(arm);
    auto frames = observe(now);
    frames_.resize(static_cast<std::size_t>(step_));
    frames_.push_back(frames ? std::make_shared<const Frames>(*frames) : nullptr);

    StepRecord record;
    record.step = step_;
    record.segment = segment_;
    record.source = source;
    record.stamp_ns = now;
    record.pose = pose_array(arm);
    record.gripper = arm.gripper;
    record.action = actions_.back().action;
    record.scene_features = backend_.scene_features();
    if (settings_.publish_embeddings && frames) {
        record.embedding = policy_.embed(frames->images);
        msg::PolicyEmbedding e;
        e.robot_id(settings_.robot_id);
        e.episode(ref_);
        e.segment(segment_);
        e.step(static_cast<std::uint32_t>(step_));
        e.human_control(source != ControlSource::robot);
        e.stamp_ns(now);
        e.embedding(record.embedding);
        if (source == ControlSource::robot && pending_samples_) {
            e.action_samples(pending_samples_->values);
            e.action_sample_count(static_cast<std::uint16_t>(pending_samples_->count));
            e.action_horizon(static_cast<std::uint16_t>(pending_samples_->horizon));
            e.action_dim(static_cast<std::uint16_t>(pending_samples_->dim));
        }
        out_.embedding = std::move(e);
    }
    pending_samples_.reset();
    if (store_ && frames) {
        store_result(store_->append_step(std::move(record), frames->side_jpeg, frames->wrist_jpeg));
    }
}

msg::EpisodeEvent& Rollout::emit_event(msg::EpisodeEventKind kind, msg::Verdict verdict, std::int64_t now) {
    msg::EpisodeEvent e;
    e.robot_id(settings_.robot_id);
    e.event_id(fmt::format("{}-{}-{}", settings_.robot_id, now, ++event_counter_));
    e.episode(ref_);
    e.kind(kind);
    e.verdict(verdict);
    e.step(static_cast<std::uint32_t>(step_));
    e.source_id(settings_.robot_id);
    e.stamp_ns(now);
    return out_.events.emplace_back(std::move(e));
}

void Rollout::store_event(nlohmann::json event) {
    if (store_) {
        store_result(store_->append_event(event));
    }
}

void Rollout::store_result(const Result<void>& result) {
    if (result) {
        return;
    }
    ++counters_.store_errors;
    if (store_problem_ != result.error().message) {
        spdlog::error("robot '{}': episode store: {} (the robot keeps running; steps are not stored)",
                      settings_.robot_id, result.error().message);
        store_problem_ = result.error().message;
    }
}

void Rollout::publish_state(std::int64_t now) {
    const ArmState arm = backend_.state();
    msg::RobotState s;
    s.robot_id(settings_.robot_id);
    s.episode(ref_);
    s.segment(segment_);
    s.step(static_cast<std::uint32_t>(step_));
    s.mode(to_message(mode_));
    s.ee_pose(to_message(arm));
    s.gripper(static_cast<float>(arm.gripper));
    for (std::size_t i = 0; i < 6; ++i) {
        s.wrench()[i] = arm.wrench[i];
    }
    s.operator_id(session_.session() ? session_.operator_id() : std::string());
    s.rewind_step(static_cast<std::uint32_t>(rewind_target_));
    s.stamp_ns(now);
    out_.state = std::move(s);
}

Vec3 Rollout::clamp_to_workspace(const Vec3& target, bool* clamped) const {
    const Vec3 inside = target.cwiseMax(settings_.workspace_min).cwiseMin(settings_.workspace_max);
    if (clamped != nullptr) {
        *clamped = (inside - target).norm() > 1e-12;
    }
    return inside;
}

}  // namespace armada::robot
