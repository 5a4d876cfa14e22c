#include "armada/robot/external_policy.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <set>

#include "armada/common/clock.hpp"
#include "armada/dds/participant.hpp"
#include "armada/messages/episodes.hpp"

namespace armada::robot {

namespace fdds = eprosima::fastdds::dds;

namespace {

using messages::StepKey;

constexpr std::size_t kept_actions = 8;  // answers to steps not reached yet, or already passed

StepKey key_of(const msg::PolicyAction& a) {
    return messages::step_key(a.episode(), a.segment(), a.step());
}

}  // namespace

class ExternalPolicy::Impl {
public:
    Impl(std::string robot_id, const config::PolicySettings& settings)
        : robot_id_(std::move(robot_id)), deadline_ns_(static_cast<std::int64_t>(settings.deadline_ms * 1e6)) {}

    std::string robot_id_;
    std::int64_t deadline_ns_;

    mutable std::mutex mutex_;
    std::condition_variable arrived_;
    std::deque<msg::PolicyAction> actions_;  // newest last
    // The policy_action writers that answered this robot and whose liveliness
    // holds: another robot's policy process does not count.
    std::set<fdds::InstanceHandle_t> writers_;
    std::optional<StepKey> last_executed_;
    ExternalPolicyCounters counters_;
    std::string last_rejection_;

    std::optional<dds::Reader<msg::PolicyAction>> reader_;

    void take(const msg::PolicyAction& a, const fdds::InstanceHandle_t& writer);
};

void ExternalPolicy::Impl::take(const msg::PolicyAction& a, const fdds::InstanceHandle_t& writer) {
    std::lock_guard lock(mutex_);
    ++counters_.actions;
    writers_.insert(writer);
    const auto& d = a.displacement();
    if (!std::isfinite(d[0]) || !std::isfinite(d[1]) || !std::isfinite(d[2]) || !std::isfinite(a.gripper())) {
        ++counters_.rejected;
        const std::string why = "the displacement or gripper is not finite";
        if (why != last_rejection_) {
            last_rejection_ = why;
            spdlog::warn("robot '{}': refused the policy_action for step {}: {}", robot_id_, a.step(), why);
        }
        return;
    }
    for (auto& kept : actions_) {
        if (key_of(kept) == key_of(a)) {
            kept = a;  // the policy changed its mind before the node got to it
            arrived_.notify_all();
            return;
        }
    }
    actions_.push_back(a);
    if (actions_.size() > kept_actions) {
        actions_.pop_front();
    }
    arrived_.notify_all();
}

Result<std::unique_ptr<ExternalPolicy>> ExternalPolicy::create(std::shared_ptr<dds::Participant> participant,
                                                               const std::string& robot_id,
                                                               const config::PolicySettings& settings) {
    auto impl = std::make_unique<Impl>(robot_id, settings);
    Impl* d = impl.get();
    dds::ReaderOptions<msg::PolicyAction> options;
    options.on_sample = [d](const msg::PolicyAction& a, const fdds::SampleInfo& info) {
        if (info.valid_data && a.robot_id() == d->robot_id_) d->take(a, info.publication_handle);
    };
    options.on_liveliness_changed = [d](const fdds::LivelinessChangedStatus& status) {
        if (status.alive_count_change < 0 || status.not_alive_count_change > 0) {
            std::lock_guard lock(d->mutex_);
            d->writers_.erase(status.last_publication_handle);
        }
    };
    auto reader = participant->create_reader<msg::PolicyAction>(std::move(options));
    if (!reader) {
        return reader.error();
    }
    impl->reader_.emplace(std::move(reader).value());
    return std::unique_ptr<ExternalPolicy>(new ExternalPolicy(std::move(impl)));
}

ExternalPolicy::ExternalPolicy(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

ExternalPolicy::~ExternalPolicy() {
    impl_->reader_.reset();  // no callback into a half-destroyed Impl
}

Result<void> ExternalPolicy::start_episode(std::uint32_t /*episode*/) {
    std::lock_guard lock(impl_->mutex_);
    // The policy process answers the observations the node publishes while idle: that is how it shows up.
    if (impl_->writers_.empty()) {
        return Error{
            fmt::format("no policy process for robot '{}': no live policy_action writer answers its "
                        "observations",
                        impl_->robot_id_)};
    }
    return success();
}

Result<MotionCommand> ExternalPolicy::act(const PolicyInput& input) {
    const StepKey wanted{input.task, input.policy_version, input.episode, input.segment,
                         static_cast<std::uint32_t>(input.step)};
    // The deadline as time left, on the steady clock: a wall-clock step must not stall the control loop.
    const std::int64_t left_ns =
        std::clamp<std::int64_t>(input.observed_ns + impl_->deadline_ns_ - now_ns(), 0, impl_->deadline_ns_);
    std::unique_lock lock(impl_->mutex_);
    auto found = impl_->actions_.end();
    const auto find = [&] {
        found = std::find_if(impl_->actions_.begin(), impl_->actions_.end(),
                             [&](const msg::PolicyAction& a) { return key_of(a) == wanted; });
        return found != impl_->actions_.end();
    };
    if (!impl_->arrived_.wait_for(lock, std::chrono::nanoseconds(left_ns), find)) {
        ++impl_->counters_.missed_deadlines;
        return Error{
            fmt::format("no policy_action for step {} (segment {}) within policy.deadline_ms {} of its "
                        "Observation: holding still",
                        input.step, input.segment, static_cast<double>(impl_->deadline_ns_) / 1e6)};
    }
    // Kept: when the arm could not move, the node asks for the same step again.
    if (impl_->last_executed_ != wanted) {
        impl_->last_executed_ = wanted;
        ++impl_->counters_.executed;
    }
    const auto& d = found->displacement();
    return MotionCommand{input.arm.position + Vec3(d[0], d[1], d[2]),
                         std::clamp(static_cast<double>(found->gripper()), 0.0, 1.0)};
}

ExternalPolicyCounters ExternalPolicy::counters() const {
    std::lock_guard lock(impl_->mutex_);
    return impl_->counters_;
}

}  // namespace armada::robot
