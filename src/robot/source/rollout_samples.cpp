// Rollout: what each step produces: the cameras' views as an Observation,
// the embedding, the stored step, events and the robot's state.

#include "armada/robot/rollout.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>

#include "armada/messages/episodes.hpp"
#include "armada/messages/images.hpp"
#include "rollout_messages.hpp"

namespace armada::robot {

std::shared_ptr<const Rollout::Frames> Rollout::observe(std::int64_t now) {
    auto captured = backend_.capture();
    if (!captured) {
        if (captured.error().message != camera_error_) {  // once per cause, not every period
            camera_error_ = captured.error().message;
            spdlog::error("robot '{}': camera: {}", settings_.robot_id, camera_error_);
        }
        last_seen_.reset();  // the policy must not act on an older step's views
        return nullptr;
    }
    if (!camera_error_.empty()) {
        spdlog::info("robot '{}': camera back", settings_.robot_id);
        camera_error_.clear();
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
        o.side_cam(messages::image_message(frames.images.side, frames.side_jpeg, "jpeg"));
        o.wrist_cam(messages::image_message(frames.images.wrist, frames.wrist_jpeg, "jpeg"));
    }
    // An external policy's deadline runs from the first Observation of a step (the key names the
    // episode: the idle views before it never count for its step 0).
    if (auto key = messages::step_key(ref_, segment_, static_cast<std::uint32_t>(step_)); key != seen_key_) {
        seen_key_ = std::move(key);
        first_seen_ns_ = now;
    }
    out_.observation = std::move(o);
    last_seen_ = std::make_shared<const Frames>(std::move(frames));
    return last_seen_;
}

void Rollout::record_step(std::int64_t now, episode_store::ControlSource source, const Vec3& displacement,
                          double gripper) {
    backend_.mark_step(step_);
    actions_.resize(static_cast<std::size_t>(step_));
    actions_.push_back({{displacement.x(), displacement.y(), displacement.z(), gripper}, source});
    const ArmState arm = backend_.state();
    poses_.resize(static_cast<std::size_t>(step_));
    poses_.push_back(arm);
    auto frames = observe(now);
    frames_.resize(static_cast<std::size_t>(step_));
    frames_.push_back(frames);

    episode_store::StepRecord record;
    record.step = step_;
    record.segment = segment_;
    record.source = source;
    record.stamp_ns = now;
    record.pose = pose_array(arm);
    record.gripper = arm.gripper;
    record.action = actions_.back().action;
    record.scene_features = backend_.scene_features();
    if (settings_.publish_embeddings && frames) {
        record.embedding = policy_.embed(frames->images, arm);
        msg::PolicyEmbedding e;
        e.robot_id(settings_.robot_id);
        e.episode(ref_);
        e.segment(segment_);
        e.step(static_cast<std::uint32_t>(step_));
        e.human_control(source != episode_store::ControlSource::robot);
        e.stamp_ns(now);
        e.embedding(record.embedding);
        if (source == episode_store::ControlSource::robot && pending_samples_) {
            e.action_samples(pending_samples_->values);
            e.action_sample_count(static_cast<std::uint16_t>(pending_samples_->count));
            e.action_horizon(static_cast<std::uint16_t>(pending_samples_->horizon));
            e.action_dim(static_cast<std::uint16_t>(pending_samples_->dim));
        }
        out_.embedding = std::move(e);
    }
    pending_samples_.reset();
    if (frames) {
        journal_.append_step(std::move(record), frames->side_jpeg, frames->wrist_jpeg);
    }
}

void Rollout::on_embedding(const msg::PolicyEmbedding& e) {
    // The views a segment starts from (step 0, or t* after a rewind) precede its first action: no step holds them.
    if (e.segment() == segment_ && e.step() == static_cast<std::uint32_t>(segment_start_)) return;
    const auto& values = e.embedding();
    const auto& ref = e.episode();
    // An earlier episode's, arriving once the next has started (or replayed to a restarted node): too late, not wrong.
    if (ref.task() == ref_.task() && ref.policy_version() == ref_.policy_version() && ref.episode() < ref_.episode()) {
        return;
    }
    // The cause decides whether it is logged (once per cause); the detail says which sample.
    const char* cause = nullptr;
    std::string detail;
    if (!messages::same_episode(ref, ref_)) {
        cause = "not this robot's running or last episode";
        detail = fmt::format("episode {} of {} {}", ref.episode(), ref.task(), ref.policy_version());
    } else if (e.segment() > segment_ ||
               (e.segment() == segment_ && (e.step() > static_cast<std::uint32_t>(step_) ||
                                            e.step() < static_cast<std::uint32_t>(segment_start_)))) {
        cause = "a step this robot has not taken";
        detail = fmt::format("step {} of segment {}", e.step(), e.segment());
    } else if (values.empty() || !std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); })) {
        cause = "empty or not finite";
        detail = fmt::format("step {}", e.step());
    }
    if (cause != nullptr) {
        ++counters_.refused_embeddings;
        if (cause != embedding_error_) {
            embedding_error_ = cause;
            spdlog::warn("robot '{}': a policy process's embedding not stored ({}): {}", settings_.robot_id, detail,
                         cause);
        }
        return;
    }
    if (journal_.step_embedding(e.segment(), static_cast<int>(e.step()), values)) {
        ++counters_.stored_embeddings;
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

void Rollout::store_event(const nlohmann::json& event) {
    journal_.event(event);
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

Vec3 Rollout::clamp_to_workspace(const Vec3& target) const {
    return target.cwiseMax(settings_.workspace_min).cwiseMin(settings_.workspace_max);
}

}  // namespace armada::robot
