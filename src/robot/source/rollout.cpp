#include "armada/robot/rollout.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "armada/messages/episodes.hpp"
#include "armada/messages/images.hpp"
#include "rollout_messages.hpp"

namespace armada::robot {

namespace {

constexpr int max_failed_moves = 10;  // one second at 10 Hz

}  // namespace

Rollout::Rollout(RolloutSettings settings, RobotBackend& backend, Policy& policy)
    : settings_(std::move(settings)),
      motion_dt_(backend.step_duration_s().value_or(settings_.control_period_s)),
      backend_(backend),
      policy_(policy),
      journal_(settings_.data_dir, settings_.robot_id, counters_.store_errors),
      rewind_(settings_.rewind_max_speed_mps, settings_.rewind_max_accel_mps2),
      teleop_(settings_.teleop_deadline_ns, settings_.teleop_max_speed_mps),
      next_episode_(settings_.first_episode),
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
        case Mode::policy: policy_step(now); break;
        case Mode::rewinding: rewind_step(now); break;
        case Mode::teleop: teleop_step(now); break;
        case Mode::holding:
            if (hold_ == HoldReason::command_deadline && now - holding_since_ns_ > settings_.reassign_after_ns) {
                spdlog::warn("robot '{}': no commands from operator '{}' for {:.1f} s; asking for another operator",
                             settings_.robot_id, session_.operator_id(), seconds(now - holding_since_ns_));
                store_event({{"kind", "gave_up"}, {"operator_id", session_.operator_id()}, {"step", step_}});
                session_.give_up(now);
                apply_session_events(now);  // holds for the next operator
            }
            hold_still(now);
            break;
        case Mode::waiting_for_operator:
        case Mode::scene_reset: hold_still(now); break;
        case Mode::finished: break;
    }
    session_.tick(now);
    apply_session_events(now);
    if (mode_ != Mode::finished) {
        if (!out_.observation) {
            (void)observe(now);  // the live view for the operator, also while not stepping
        }
        publish_state(now);
    } else if (!finish_published_) {
        // Once: the operator's console and the recording see the robot done, not still in its last mode.
        publish_state(now);
        finish_published_ = true;
    }
}

void Rollout::start_episode(std::int64_t now) {
    const std::uint32_t number = next_episode_++;
    auto started = backend_.start_episode(number);
    if (started) {
        started = policy_.start_episode(number);
    }
    if (!started) {
        // Once per cause: a driver or policy process that is not up yet is retried every second.
        if (started.error().message != start_error_) {
            start_error_ = started.error().message;
            spdlog::error("robot '{}': cannot start episode {}: {}", settings_.robot_id, number, start_error_);
        }
        --next_episode_;
        next_start_ns_ = now + 1'000'000'000;
        return;
    }
    start_error_.clear();
    if (!settings_.counter_file.empty()) {
        if (auto counted = episode_store::write_episode_counter(settings_.counter_file, next_episode_); !counted) {
            ++counters_.store_errors;
            if (counted.error().message != counter_error_) {
                spdlog::error("robot '{}': the episode counter: {} (a restart without the store may reuse episode {})",
                              settings_.robot_id, counted.error().message, number);
            }
            counter_error_ = counted.error().message;
        } else {
            counter_error_.clear();
        }
    }
    ref_.task(settings_.task);
    ref_.policy_version(settings_.policy_version);
    ref_.episode(number);
    segment_ = 0;
    segment_start_ = 0;
    step_ = 0;
    failed_moves_in_a_row_ = 0;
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
        frames_.push_back(std::move(frames));
    }
    journal_.start(number, {{"robot_id", settings_.robot_id},
                            {"task", settings_.task},
                            {"policy_version", settings_.policy_version},
                            {"episode", number},
                            {"backend", settings_.backend},
                            {"max_steps", settings_.max_steps},
                            {"control_rate_hz", 1.0 / settings_.control_period_s},
                            {"started_ns", now}});
    if (!frames_.empty()) {
        episode_store::StepRecord start;
        start.stamp_ns = now;
        start.pose = pose_array(poses_.front());
        start.gripper = poses_.front().gripper;
        start.scene_features = backend_.scene_features();
        journal_.append_step(std::move(start), frames_.front()->side_jpeg, frames_.front()->wrist_jpeg);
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
    PolicyInput input;
    input.task = ref_.task().to_string();
    input.policy_version = ref_.policy_version().to_string();
    input.episode = ref_.episode();
    input.segment = segment_;
    input.step = step_;
    input.arm = backend_.state();
    input.observed_ns = first_seen_ns_;
    input.frames = last_seen_ ? &last_seen_->images : nullptr;
    pending_samples_ = settings_.publish_embeddings ? policy_.sample_actions(input) : std::nullopt;
    auto acted = policy_.act(input);
    if (!acted) {  // no command this period: the arm stays where it is
        on_move(now, acted.error(), "policy");
        return;
    }
    MotionCommand command = acted.value();
    const ArmState before = backend_.state();
    command.position = clamp_to_workspace(command.position);
    const auto moved = backend_.move(command);
    on_move(now, moved, "policy step");
    if (!moved) return;
    ++step_;
    ++counters_.policy_steps;
    record_step(now, episode_store::ControlSource::robot, command.position - before.position, command.gripper);
    if (backend_.task_done().value_or(false)) {
        end_episode(now, msg::END_TASK_DONE, msg::VERDICT_SUCCESS, settings_.robot_id);
    }
}

// ---------------------------------------------------------------- alerts and rewinds

void Rollout::on_alert(const msg::FailureAlert& alert, std::int64_t now) {
    if (mode_ != Mode::policy || !messages::same_episode(alert.episode(), ref_) || alert.segment() != segment_ ||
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
    spdlog::info(
        "robot '{}': {} alert at step {} (index {:.4f} > {:.4f}); rewinding from step {} "
        "to {}",
        settings_.robot_id, alert.detector().to_string(), alert.step(), alert.index(), alert.threshold(), step_,
        rewind_target_);
    // The recorded trajectory backwards: the pose after step t-1, t-2, ..., t*.
    std::vector<Vec3> path;
    std::vector<double> grippers;
    for (int t = step_ - 1; t >= rewind_target_; --t) {
        path.push_back(poses_[static_cast<std::size_t>(t)].position);
        grippers.push_back(poses_[static_cast<std::size_t>(t)].gripper);
    }
    rewind_.start(std::move(path), std::move(grippers), backend_.state().position);
    rewind_started_ns_ = now;
    rewind_path_done_ns_ = 0;
    mode_ = Mode::rewinding;
}

void Rollout::rewind_step(std::int64_t now) {
    const Vec3 before = backend_.state().position;
    const auto moved = backend_.move(rewind_.next(motion_dt_, backend_.state().gripper));
    on_move(now, moved, "rewind");
    if (!moved) return;
    rewind_.add_distance((backend_.state().position - before).norm());
    if (!rewind_.path_done()) return;
    // A physical arm settles near its last command, not on it: within a
    // millimetre it has arrived; still off after a second, it is as close as it gets.
    constexpr double arrived_m = 1e-3;
    constexpr double settle_s = 1.0;
    if (rewind_path_done_ns_ == 0) rewind_path_done_ns_ = now;
    const Vec3 target = poses_[static_cast<std::size_t>(rewind_target_)].position;
    const double off = (backend_.state().position - target).norm();
    if (off < arrived_m) {
        finish_rewind(now);
    } else if (seconds(now - rewind_path_done_ns_) >= settle_s) {
        spdlog::warn("robot '{}': rewound to {:.1f} mm from step {}'s pose (the arm settled there)", settings_.robot_id,
                     1000.0 * off, rewind_target_);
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
                     {"distance_m", rewind_.distance()},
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
    segment_start_ = rewind_target_;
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
        reference.side_cam(messages::image_message(f.images.side, f.side_jpeg, "jpeg"));
        reference.wrist_cam(messages::image_message(f.images.wrist, f.wrist_jpeg, "jpeg"));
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
                 rewind_.distance(), rewind_target_);
}

// ---------------------------------------------------------------- episode end

msg::GroundTruth Rollout::ground_truth() const {
    msg::GroundTruth truth;
    const auto done = backend_.task_done();
    // From the first alert on, the simulation's counterfactual; before any, the episode itself.
    const std::optional<bool> alone =
        policy_would_succeed_ ? policy_would_succeed_ : (policy_only_ ? done : std::nullopt);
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
    session_.withdraw(now);
    const auto done = backend_.task_done();
    const bool success = verdict == msg::VERDICT_SUCCESS;
    nlohmann::json summary{{"robot_id", settings_.robot_id},
                           {"task", settings_.task},
                           {"policy_version", settings_.policy_version},
                           {"episode", ref_.episode()},
                           {"steps", step_},
                           {"segments", segment_ + 1},
                           {"verdict", messages::verdict_name(verdict)},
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
    journal_.finish(ref_, summary, verdict != msg::VERDICT_NONE, truth.known());
    ++counters_.episodes;
    if (success) {
        ++counters_.successes;
    }
    spdlog::info("robot '{}': episode {} ended at step {}: {} ({}); {} alert(s), {} human step(s)", settings_.robot_id,
                 ref_.episode(), step_, messages::verdict_name(verdict), verdict_source, alerts_.size(),
                 intervention_steps_);
    after_episode(now);
}

void Rollout::after_episode(std::int64_t now) {
    hold_ = HoldReason::none;
    next_start_ns_ = now + static_cast<std::int64_t>(settings_.pause_between_episodes_s * 1e9);
    const bool all_done =
        settings_.episodes > 0 && counters_.episodes >= static_cast<std::uint64_t>(settings_.episodes);
    mode_ = all_done ? Mode::finished : Mode::idle;
}

void Rollout::stop(std::int64_t now) {
    if (mode_ == Mode::idle || mode_ == Mode::finished) {
        return;
    }
    abandon_episode(now, "stopped");
    mode_ = Mode::finished;
    publish_state(now);
    finish_published_ = true;
}

void Rollout::abandon_episode(std::int64_t now, const std::string& why) {
    store_event({{"kind", why}, {"step", step_}});
    emit_event(msg::EVENT_EPISODE_END, msg::VERDICT_NONE, now).end_reason(msg::END_STOPPED);
    session_.withdraw(now);
    journal_.interrupt();  // no summary: the episode was interrupted; its steps stay on disk
}

void Rollout::on_move(std::int64_t now, const Result<void>& moved, const char* what) {
    if (moved) {
        failed_moves_in_a_row_ = 0;
        return;
    }
    ++counters_.failed_moves;
    if (failed_moves_in_a_row_++ == 0) {  // once per run of failures; the counter has the rest
        spdlog::error("robot '{}': {}: {}", settings_.robot_id, what, moved.error().message);
    }
    if (failed_moves_in_a_row_ < max_failed_moves) return;
    // An operator serving the robot decides what becomes of the episode: it holds for them.
    if (session_.phase() == fleet::RobotSession::Phase::served) return;
    spdlog::error("robot '{}': {} control periods failed in a row: episode {} ends, interrupted", settings_.robot_id,
                  failed_moves_in_a_row_, ref_.episode());
    abandon_episode(now, "backend_failed");
    ++counters_.episodes;
    ++counters_.interrupted_episodes;
    after_episode(now);
}

}  // namespace armada::robot
