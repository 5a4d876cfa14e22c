#include "armada/robot/external_backend.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <mutex>
#include <optional>

#include "armada/common/clock.hpp"
#include "armada/common/first_error.hpp"
#include "armada/dds/participant.hpp"
#include "armada/messages/images.hpp"

namespace armada::robot {

namespace fdds = eprosima::fastdds::dds;
using steady = std::chrono::steady_clock;

namespace {

// The reader's deadline: the node's timeout, never below what qos.xml requests
// (a driver offering that still matches).
std::function<void(fdds::DataReaderQos&)> deadline_at_least(double ms) {
    return [wanted = eprosima::fastrtps::Duration_t(ms / 1000.0)](fdds::DataReaderQos& qos) {
        if (qos.deadline().period < wanted) qos.deadline().period = wanted;
    };
}

bool finite_pose(const msg::ArmState& s) {
    for (double v : s.ee_pose().position()) {
        if (!std::isfinite(v)) return false;
    }
    for (double v : s.ee_pose().rot6d()) {
        if (!std::isfinite(v)) return false;
    }
    for (double v : s.wrench()) {
        if (!std::isfinite(v)) return false;
    }
    return std::isfinite(s.gripper());
}

ArmState to_arm_state(const msg::ArmState& s) {
    ArmState arm;
    const auto& p = s.ee_pose().position();
    arm.position = Vec3(p[0], p[1], p[2]);
    for (std::size_t i = 0; i < 6; ++i) {
        arm.rot6d[i] = s.ee_pose().rot6d()[i];
        arm.wrench[i] = s.wrench()[i];
    }
    arm.gripper = std::clamp(static_cast<double>(s.gripper()), 0.0, 1.0);
    return arm;
}

double ms_since(steady::time_point then) {
    return std::chrono::duration<double, std::milli>(steady::now() - then).count();
}

}  // namespace

class ExternalBackend::Impl {
public:
    Impl(std::string robot_id, const config::ExternalBackendSettings& settings, double control_period_s)
        : robot_id_(std::move(robot_id)), settings_(settings), control_period_s_(control_period_s) {}

    Result<void> start(const std::shared_ptr<dds::Participant>& participant);

    std::string robot_id_;
    config::ExternalBackendSettings settings_;
    double control_period_s_;

    mutable std::mutex mutex_;
    std::optional<msg::ArmState> state_;
    steady::time_point state_arrived_;
    std::optional<msg::CameraFrames> frames_;
    steady::time_point frames_arrived_;
    // arm_state writers whose liveliness holds, every robot's: none left means
    // this driver is gone too, before its timeout tells.
    int alive_writers_ = 0;
    ExternalBackendCounters counters_;
    std::string last_rejection_;

    std::optional<CameraFrames> decoded_;  // frames_ decoded once
    std::uint64_t decoded_arrival_ = 0;    // which arrival (counters_.frames) decoded_ is
    std::uint64_t command_seq_ = 0;

    std::optional<dds::Reader<msg::ArmState>> state_reader_;
    std::optional<dds::Reader<msg::CameraFrames>> frames_reader_;
    std::optional<dds::Writer<msg::ArmCommand>> command_writer_;

    // Why the driver cannot be commanded now; nullopt while it can. Call with mutex_ held.
    std::optional<std::string> silence() const;
    void reject(const std::string& why);
};

std::optional<std::string> ExternalBackend::Impl::silence() const {
    if (!state_) {
        return fmt::format("no arm_state from a driver for robot '{}' yet (is the driver running?)", robot_id_);
    }
    if (alive_writers_ == 0) {
        return fmt::format("the arm driver of robot '{}' lost its liveliness", robot_id_);
    }
    // No changing figure in the text: the node logs each cause once, by its message.
    if (ms_since(state_arrived_) > settings_.timeout_ms) {
        return fmt::format("the arm driver of robot '{}' is silent: no arm_state for over external.timeout_ms ({} ms)",
                           robot_id_, settings_.timeout_ms);
    }
    if (state_->fault()) {
        return fmt::format(
            "the arm driver of robot '{}' reports a fault: {}", robot_id_,
            state_->fault_reason().size() == 0 ? std::string("(no reason given)") : state_->fault_reason().to_string());
    }
    return std::nullopt;
}

void ExternalBackend::Impl::reject(const std::string& why) {
    ++counters_.rejected;
    if (why != last_rejection_) {  // once per kind of bad sample
        last_rejection_ = why;
        spdlog::warn("robot '{}': refused a sample of the arm driver: {}", robot_id_, why);
    }
}

Result<void> ExternalBackend::Impl::start(const std::shared_ptr<dds::Participant>& participant) {
    dds::ReaderOptions<msg::ArmState> state_options;
    state_options.adjust_qos = deadline_at_least(settings_.timeout_ms);
    state_options.on_sample = [this](const msg::ArmState& s, const fdds::SampleInfo& info) {
        if (!info.valid_data || s.robot_id() != robot_id_) return;
        std::lock_guard lock(mutex_);
        if (!finite_pose(s)) {
            reject(fmt::format("arm_state seq {}: the pose, gripper or wrench is not finite", s.seq()));
            return;
        }
        state_ = s;
        state_arrived_ = steady::now();
        alive_writers_ = std::max(alive_writers_, 1);
        ++counters_.states;
    };
    state_options.on_liveliness_changed = [this](const fdds::LivelinessChangedStatus& status) {
        std::lock_guard lock(mutex_);
        alive_writers_ = status.alive_count;
        if (status.alive_count == 0 && state_) {
            spdlog::warn("robot '{}': the arm driver lost its liveliness: holding still", robot_id_);
        }
    };
    dds::ReaderOptions<msg::CameraFrames> frames_options;
    frames_options.adjust_qos = deadline_at_least(settings_.camera_timeout_ms);
    frames_options.on_sample = [this](const msg::CameraFrames& f, const fdds::SampleInfo& info) {
        if (!info.valid_data || f.robot_id() != robot_id_) return;
        std::lock_guard lock(mutex_);
        frames_ = f;
        frames_arrived_ = steady::now();
        ++counters_.frames;
    };
    auto states = participant->create_reader<msg::ArmState>(std::move(state_options));
    auto frames = participant->create_reader<msg::CameraFrames>(std::move(frames_options));
    auto commands = participant->create_writer<msg::ArmCommand>();
    if (auto created = first_error(states, frames, commands); !created) {
        return created;
    }
    state_reader_.emplace(std::move(states).value());
    frames_reader_.emplace(std::move(frames).value());
    command_writer_.emplace(std::move(commands).value());
    return success();
}

Result<std::unique_ptr<ExternalBackend>> ExternalBackend::create(std::shared_ptr<dds::Participant> participant,
                                                                 const std::string& robot_id,
                                                                 const config::ExternalBackendSettings& settings,
                                                                 const ArmLimits& limits, double control_period_s) {
    auto impl = std::make_unique<Impl>(robot_id, settings, control_period_s);
    if (auto started = impl->start(participant); !started) {
        return started.error();
    }
    return std::unique_ptr<ExternalBackend>(new ExternalBackend(std::move(impl), limits));
}

ExternalBackend::ExternalBackend(std::unique_ptr<Impl> impl, ArmLimits limits)
    : impl_(std::move(impl)), limits_(std::move(limits)) {}

ExternalBackend::~ExternalBackend() {
    // The readers go first: no callback may run into a half-destroyed Impl.
    impl_->state_reader_.reset();
    impl_->frames_reader_.reset();
}

ArmState ExternalBackend::state() const {
    std::lock_guard lock(impl_->mutex_);
    return impl_->state_ ? to_arm_state(*impl_->state_) : ArmState{};
}

Result<void> ExternalBackend::move(const MotionCommand& command) {
    msg::ArmCommand c;
    {
        std::lock_guard lock(impl_->mutex_);
        if (auto silent = impl_->silence()) {
            ++impl_->counters_.silent_periods;
            return Error{*silent};
        }
        c.seq(++impl_->command_seq_);
        ++impl_->counters_.commands;
    }
    c.robot_id(impl_->robot_id_);
    c.stamp_ns(now_ns());
    c.position({command.position.x(), command.position.y(), command.position.z()});
    c.gripper(static_cast<float>(command.gripper));
    c.period_s(impl_->control_period_s_);
    return impl_->command_writer_->write(c);
}

Result<CameraFrames> ExternalBackend::capture() {
    std::lock_guard lock(impl_->mutex_);
    Impl& d = *impl_;
    if (!d.frames_) {
        return Error{fmt::format("no camera_frames from a driver for robot '{}' yet", d.robot_id_)};
    }
    if (ms_since(d.frames_arrived_) > d.settings_.camera_timeout_ms) {
        return Error{
            fmt::format("no camera_frames for over external.camera_timeout_ms ({} ms)", d.settings_.camera_timeout_ms)};
    }
    // Keyed by arrival, not by seq: a driver that never counts still gets its new frames shown.
    if (!d.decoded_ || d.decoded_arrival_ != d.counters_.frames) {
        const std::string where = fmt::format("camera_frames seq {}", d.frames_->seq());
        auto side = messages::decode_image(d.frames_->side_cam(), where + ": side_cam");
        auto wrist = messages::decode_image(d.frames_->wrist_cam(), where + ": wrist_cam");
        if (auto decoded = first_error(side, wrist); !decoded) {
            d.reject(decoded.error().message);
            d.frames_.reset();  // not offered again: the next good frame replaces it
            d.decoded_.reset();
            return decoded.error();
        }
        d.decoded_ = CameraFrames{std::move(side).value(), std::move(wrist).value()};
        d.decoded_arrival_ = d.counters_.frames;
    }
    return *d.decoded_;
}

Result<void> ExternalBackend::start_episode(std::uint32_t /*episode*/) {
    std::lock_guard lock(impl_->mutex_);
    if (auto silent = impl_->silence()) {
        return Error{*silent};
    }
    return success();
}

ExternalBackendCounters ExternalBackend::counters() const {
    std::lock_guard lock(impl_->mutex_);
    return impl_->counters_;
}

}  // namespace armada::robot
