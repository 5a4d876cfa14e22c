#include "armada/fleet/robot_queue_agent.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <map>
#include <mutex>

#include "armada/common/clock.hpp"
#include "armada/common/task_thread.hpp"
#include "armada/dds/participant.hpp"

namespace armada::fleet {

namespace fdds = eprosima::fastdds::dds;

namespace {

// One Assignment and one OperatorStatus reader per participant, shared by the
// robot agents on it: a host running many robots (a simulated fleet) decodes
// each sample once, not once per robot.
class QueueHub {
public:
    static Result<std::shared_ptr<QueueHub>> of(const std::shared_ptr<dds::Participant>& participant);

    void add(const std::string& robot_id, RobotQueueAgent::Impl* agent) {
        std::lock_guard lock(mutex_);
        agents_[robot_id] = agent;
    }
    void remove(const std::string& robot_id) {
        std::lock_guard lock(mutex_);
        agents_.erase(robot_id);
    }

private:
    Result<void> start(const std::shared_ptr<dds::Participant>& participant);

    std::mutex mutex_;  // held while a callback hands a sample to an agent
    std::map<std::string, RobotQueueAgent::Impl*> agents_;
    std::optional<dds::Reader<msg::Assignment>> assignments_;
    std::optional<dds::Reader<msg::OperatorStatus>> operators_;
};

std::mutex hubs_mutex;
std::map<const dds::Participant*, std::weak_ptr<QueueHub>> hubs;

}  // namespace

class RobotQueueAgent::Impl {
public:
    // Called by the hub on a DDS thread: only hand over.
    void deliver(const msg::Assignment& a) {
        thread_.post([this, a] { on_assignment(a); });
    }
    void deliver(const msg::OperatorStatus& s) {
        thread_.post([this, s] { on_operator_status(s); });
    }

    Impl(std::shared_ptr<dds::Participant> participant, RobotQueueAgentOptions options)
        : participant_(std::move(participant)), options_(std::move(options)),
          prefix_(fmt::format("{}-{:x}", options_.robot_id, now_ns() / 1'000'000)) {}

    Result<void> start();
    void stop();
    Result<std::string> request(const RequestSpec& spec);
    Result<void> cancel();
    Result<void> ask_again();
    Phase phase() const {
        std::lock_guard lock(mutex_);
        return phase_;
    }

private:
    void on_assignment(const msg::Assignment& a);
    void requeue_unserved(const msg::Assignment& a, std::unique_lock<std::mutex>& lock);
    std::string ask_at_front(std::unique_lock<std::mutex>& lock, const std::string& why);
    void on_operator_status(const msg::OperatorStatus& s);
    void operator_lost(const msg::Assignment& a, std::unique_lock<std::mutex>& lock);
    void ack(const msg::Assignment& a, bool accepted);
    Result<void> write_request(const msg::InterventionRequest& r);

    std::shared_ptr<dds::Participant> participant_;
    RobotQueueAgentOptions options_;
    std::string prefix_;  // request ids never repeat across restarts of the robot
    std::optional<dds::Writer<msg::InterventionRequest>> request_writer_;
    std::optional<dds::Writer<msg::AssignmentAck>> ack_writer_;
    std::shared_ptr<QueueHub> hub_;
    TaskThread thread_;

    mutable std::mutex mutex_;
    Phase phase_ = Phase::idle;
    std::optional<msg::InterventionRequest> request_;  // the live (or last served) request
    std::string offered_id_;
    std::optional<msg::Assignment> serving_;
    std::uint64_t counter_ = 0;
};

Result<void> RobotQueueAgent::Impl::start() {
    auto requests = participant_->create_writer<msg::InterventionRequest>();
    auto acks = participant_->create_writer<msg::AssignmentAck>();
    if (!requests || !acks) {
        return !requests ? requests.error() : acks.error();
    }
    request_writer_.emplace(std::move(requests).value());
    ack_writer_.emplace(std::move(acks).value());
    auto hub = QueueHub::of(participant_);
    if (!hub) {
        return hub.error();
    }
    hub_ = std::move(hub).value();
    hub_->add(options_.robot_id, this);
    return success();
}

Result<void> RobotQueueAgent::Impl::write_request(const msg::InterventionRequest& r) {
    return request_writer_->write(r);
}

Result<std::string> RobotQueueAgent::Impl::request(const RequestSpec& spec) {
    msg::InterventionRequest r;
    {
        std::lock_guard lock(mutex_);
        r.robot_id(options_.robot_id);
        r.request_id(fmt::format("{}-{}", prefix_, ++counter_));
        r.episode(spec.episode);
        r.step(spec.step);
        r.reason(spec.reason);
        r.index(spec.index);
        r.threshold(spec.threshold);
        r.rewind_step(spec.rewind_step);
        r.enqueued_ns(now_ns());
        request_ = r;
        phase_ = Phase::waiting;
        offered_id_.clear();
    }
    if (auto written = write_request(r); !written) {
        return written.error();
    }
    return r.request_id().to_string();
}

Result<void> RobotQueueAgent::Impl::cancel() {
    std::optional<msg::InterventionRequest> r;
    {
        std::lock_guard lock(mutex_);
        if (phase_ != Phase::waiting && phase_ != Phase::offered) {
            return success();
        }
        r = request_;
        phase_ = Phase::idle;
    }
    return request_writer_->dispose(*r);
}

Result<void> RobotQueueAgent::Impl::ask_again() {
    std::unique_lock lock(mutex_);
    if (!serving_) {
        return Error{fmt::format("robot '{}' has no session to give up", options_.robot_id)};
    }
    const msg::Assignment session = *serving_;  // operator_lost() clears serving_
    operator_lost(session, lock);
    return success();
}

void RobotQueueAgent::Impl::ack(const msg::Assignment& a, bool accepted) {
    msg::AssignmentAck ack;
    ack.robot_id(options_.robot_id);
    ack.party(msg::ACK_FROM_ROBOT);
    ack.assignment_id(a.assignment_id());
    ack.sender_id(options_.robot_id);
    ack.accepted(accepted);
    ack.stamp_ns(now_ns());
    if (auto written = ack_writer_->write(ack); !written) {
        spdlog::error("{}", written.error().message);
    }
}

void RobotQueueAgent::Impl::on_assignment(const msg::Assignment& a) {
    std::unique_lock lock(mutex_);
    const bool for_request = request_ && a.request_id() == request_->request_id();
    const bool serving_this = serving_ && serving_->assignment_id() == a.assignment_id();
    switch (a.state()) {
        case msg::ASSIGNMENT_OFFERED: {
            const bool accept = for_request && (phase_ == Phase::waiting || phase_ == Phase::offered);
            if (accept) {
                phase_ = Phase::offered;
                offered_id_ = a.assignment_id().to_string();
            }
            lock.unlock();
            ack(a, accept);
            return;
        }
        case msg::ASSIGNMENT_ACTIVE: {
            if (serving_this) {
                return;  // republished
            }
            // A late copy of an assignment already released is not a new session.
            const bool ours = phase_ != Phase::idle && (a.assignment_id() == offered_id_ || for_request);
            if (!ours) {
                return;
            }
            phase_ = Phase::served;
            serving_ = a;
            const auto served = *request_;
            lock.unlock();
            (void)request_writer_->dispose(served);  // served: out of the queue
            if (options_.on_active) {
                options_.on_active(a);
            }
            return;
        }
        case msg::ASSIGNMENT_RELEASED:
            if (serving_this) {
                serving_.reset();
                phase_ = Phase::idle;
                lock.unlock();
                if (options_.on_released) {
                    options_.on_released(a);
                }
            } else if (phase_ == Phase::offered && a.assignment_id() == offered_id_) {
                requeue_unserved(a, lock);
            }
            return;
        case msg::ASSIGNMENT_REVOKED: {
            if (a.assignment_id() == offered_id_ && phase_ == Phase::offered) {
                phase_ = Phase::waiting;  // the request is still queued
                offered_id_.clear();
                return;
            }
            if (serving_this) {
                operator_lost(a, lock);
            }
            return;
        }
    }
}

// A fresh copy of the live request under a new id, with the reason every
// policy serves first; unlocks, logs why and publishes it. Returns the new id.
std::string RobotQueueAgent::Impl::ask_at_front(std::unique_lock<std::mutex>& lock, const std::string& why) {
    serving_.reset();
    msg::InterventionRequest again = *request_;
    again.request_id(fmt::format("{}-{}", prefix_, ++counter_));
    again.reason(msg::REASON_OPERATOR_LOST);
    request_ = again;
    phase_ = Phase::waiting;
    offered_id_.clear();
    lock.unlock();
    spdlog::warn("robot '{}': {}; asking again", options_.robot_id, why);
    (void)write_request(again);
    return again.request_id().to_string();
}

// The accepted session ended without this robot seeing it start: not served.
void RobotQueueAgent::Impl::requeue_unserved(const msg::Assignment& a, std::unique_lock<std::mutex>& lock) {
    const std::string old_id = request_->request_id().to_string();
    const std::string new_id =
        ask_at_front(lock, fmt::format("assignment {} ended before its start reached this robot", a.assignment_id().to_string()));
    if (options_.on_requeued) {
        options_.on_requeued(old_id, new_id);
    }
}

// The operator was lost mid-session: hold, and ask again at the front.
void RobotQueueAgent::Impl::operator_lost(const msg::Assignment& a, std::unique_lock<std::mutex>& lock) {
    ask_at_front(lock, fmt::format("operator '{}' lost mid-session; holding", a.operator_id().to_string()));
    if (options_.on_operator_lost) {
        options_.on_operator_lost(a);
    }
}

void RobotQueueAgent::Impl::on_operator_status(const msg::OperatorStatus& s) {
    std::unique_lock lock(mutex_);
    if (!serving_ || s.operator_id() != serving_->operator_id()) {
        return;
    }
    const bool names_session = s.assignment_id() == serving_->assignment_id();
    if (s.state() == msg::OPERATOR_OFFLINE || s.state() == msg::OPERATOR_AWAY) {
        const msg::Assignment session = *serving_;  // operator_lost() clears serving_
        operator_lost(session, lock);
        return;
    }
    // Idle naming this session, or already busy with another: the session is over.
    if ((s.state() == msg::OPERATOR_IDLE && names_session) ||
        (s.state() == msg::OPERATOR_BUSY && !names_session)) {
        msg::Assignment ended = *serving_;
        ended.state(msg::ASSIGNMENT_RELEASED);
        serving_.reset();
        phase_ = Phase::idle;
        lock.unlock();
        if (options_.on_released) {
            options_.on_released(ended);
        }
    }
}

void RobotQueueAgent::Impl::stop() {
    if (hub_) {
        hub_->remove(options_.robot_id);
    }
    thread_.stop();
    if (request_writer_) {
        (void)request_writer_->wait_for_acknowledgments(std::chrono::seconds(2));
        (void)ack_writer_->wait_for_acknowledgments(std::chrono::seconds(2));
    }
}

namespace {

Result<std::shared_ptr<QueueHub>> QueueHub::of(const std::shared_ptr<dds::Participant>& participant) {
    std::lock_guard lock(hubs_mutex);
    if (auto existing = hubs[participant.get()].lock()) {
        return existing;
    }
    auto hub = std::make_shared<QueueHub>();
    if (auto started = hub->start(participant); !started) {
        return started.error();
    }
    hubs[participant.get()] = hub;
    return hub;
}

Result<void> QueueHub::start(const std::shared_ptr<dds::Participant>& participant) {
    dds::ReaderOptions<msg::Assignment> assignment_options;
    assignment_options.on_sample = [this](const msg::Assignment& a, const fdds::SampleInfo& info) {
        if (!info.valid_data) {
            return;
        }
        std::lock_guard lock(mutex_);
        if (auto agent = agents_.find(a.robot_id().to_string()); agent != agents_.end()) {
            agent->second->deliver(a);
        }
    };
    auto assignments = participant->create_reader<msg::Assignment>(std::move(assignment_options));
    if (!assignments) {
        return assignments.error();
    }
    assignments_.emplace(std::move(assignments).value());
    // The operator's own status ends a session too: no dispatcher needs to
    // survive for a robot to learn that its operator is done or gone.
    dds::ReaderOptions<msg::OperatorStatus> operator_options;
    operator_options.on_sample = [this](const msg::OperatorStatus& s, const fdds::SampleInfo& info) {
        if (!info.valid_data) {
            return;
        }
        std::lock_guard lock(mutex_);
        for (auto& [robot, agent] : agents_) {
            agent->deliver(s);
        }
    };
    auto operators = participant->create_reader<msg::OperatorStatus>(std::move(operator_options));
    if (!operators) {
        return operators.error();
    }
    operators_.emplace(std::move(operators).value());
    return success();
}

}  // namespace

Result<std::unique_ptr<RobotQueueAgent>> RobotQueueAgent::start(
    std::shared_ptr<dds::Participant> participant, RobotQueueAgentOptions options) {
    auto impl = std::make_unique<Impl>(std::move(participant), std::move(options));
    if (auto started = impl->start(); !started) {
        impl->stop();
        return started.error();
    }
    return std::unique_ptr<RobotQueueAgent>(new RobotQueueAgent(std::move(impl)));
}

RobotQueueAgent::RobotQueueAgent(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotQueueAgent::~RobotQueueAgent() { impl_->stop(); }
Result<std::string> RobotQueueAgent::request(const RequestSpec& spec) { return impl_->request(spec); }
Result<void> RobotQueueAgent::cancel() { return impl_->cancel(); }
Result<void> RobotQueueAgent::ask_again() { return impl_->ask_again(); }
RobotQueueAgent::Phase RobotQueueAgent::phase() const { return impl_->phase(); }

}  // namespace armada::fleet
