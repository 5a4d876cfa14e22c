#include "armada/fleet/robot_queue_agent.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <map>
#include <set>

#include "armada/common/clock.hpp"
#include "armada/common/first_error.hpp"
#include "armada/dds/participant.hpp"

namespace armada::fleet {

namespace fdds = eprosima::fastdds::dds;

namespace {

// The readers one participant's robots share.
class QueueHub {
public:
    static Result<std::shared_ptr<QueueHub>> of(const std::shared_ptr<dds::Participant>& participant);

    void add(const RobotQueueLinkOptions* robot) {
        std::lock_guard lock(mutex_);
        robots_[robot->robot_id] = robot;
    }
    // No delivery to the robot once it returns.
    void remove(const std::string& robot_id) {
        std::lock_guard lock(mutex_);
        robots_.erase(robot_id);
    }

private:
    Result<void> start(const std::shared_ptr<dds::Participant>& participant);
    // An operator whose writer died (liveliness lost, its participant's lease
    // ended): told to every robot as OFFLINE, as a clean exit would have.
    void operator_gone(const std::set<std::string>& operator_ids);

    std::mutex mutex_;  // held while a callback hands a sample to a robot
    std::map<std::string, const RobotQueueLinkOptions*> robots_;
    std::map<fdds::InstanceHandle_t, std::string> operator_instances_;
    std::map<fdds::InstanceHandle_t, std::set<std::string>> operator_writers_;
    std::optional<dds::Reader<msg::Assignment>> assignments_;
    std::optional<dds::Reader<msg::OperatorStatus>> operators_;
};

std::mutex hubs_mutex;
std::map<const dds::Participant*, std::weak_ptr<QueueHub>> hubs;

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
        if (auto robot = robots_.find(a.robot_id().to_string()); robot != robots_.end()) {
            robot->second->on_assignment(a);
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
            std::set<std::string> gone;
            {
                std::lock_guard lock(mutex_);
                if (auto found = operator_instances_.find(info.instance_handle); found != operator_instances_.end()) {
                    gone.insert(found->second);
                }
            }
            operator_gone(gone);
            return;
        }
        std::lock_guard lock(mutex_);
        operator_instances_[info.instance_handle] = s.operator_id().to_string();
        operator_writers_[info.publication_handle].insert(s.operator_id().to_string());
        for (const auto& [id, robot] : robots_) {
            robot->on_operator_status(s);
        }
    };
    operator_options.on_liveliness_changed = [this](const fdds::LivelinessChangedStatus& s) {
        if (s.alive_count_change >= 0) {
            return;
        }
        // That writer is forgotten (its next status, if it comes back, names it
        // again); an operator another live writer speaks for is not gone.
        std::set<std::string> gone;
        {
            std::lock_guard lock(mutex_);
            auto found = operator_writers_.find(s.last_publication_handle);
            if (found == operator_writers_.end()) {
                return;
            }
            gone = std::move(found->second);
            operator_writers_.erase(found);
            for (const auto& [writer, ids] : operator_writers_) {
                for (const auto& id : ids) gone.erase(id);
            }
        }
        operator_gone(gone);
    };
    auto operators = participant->create_reader<msg::OperatorStatus>(std::move(operator_options));
    if (!operators) {
        return operators.error();
    }
    operators_.emplace(std::move(operators).value());
    return success();
}

void QueueHub::operator_gone(const std::set<std::string>& operator_ids) {
    std::lock_guard lock(mutex_);
    for (const auto& operator_id : operator_ids) {
        msg::OperatorStatus offline;
        offline.operator_id(operator_id);
        offline.state(msg::OPERATOR_OFFLINE);
        offline.stamp_ns(now_ns());
        for (const auto& [id, robot] : robots_) {
            robot->on_operator_status(offline);
        }
    }
}

}  // namespace

class RobotQueueLink::Impl {
public:
    Impl(std::shared_ptr<dds::Participant> participant, RobotQueueLinkOptions options)
        : participant_(std::move(participant)), options_(std::move(options)) {}

    Result<void> start() {
        auto requests = participant_->create_writer<msg::InterventionRequest>();
        if (!requests) {
            return requests.error();
        }
        requests_.emplace(std::move(requests).value());
        auto acks = participant_->create_writer<msg::AssignmentAck>();
        if (!acks) {
            return acks.error();
        }
        acks_.emplace(std::move(acks).value());
        auto hub = QueueHub::of(participant_);
        if (!hub) {
            return hub.error();
        }
        hub_ = std::move(hub).value();
        hub_->add(&options_);
        return success();
    }

    void stop() {
        if (hub_) {
            hub_->remove(options_.robot_id);
        }
        if (requests_) {
            (void)requests_->wait_for_acknowledgments(std::chrono::seconds(2));
        }
        if (acks_) {
            (void)acks_->wait_for_acknowledgments(std::chrono::seconds(2));
        }
    }

    Result<void> write(const QueueOutputs& out) {
        FirstError first;
        for (auto r : out.withdrawals) {
            r.withdrawn(true);
            first.keep(requests_->write(r));
        }
        for (const auto& r : out.requests) first.keep(requests_->write(r));
        for (const auto& a : out.acks) first.keep(acks_->write(a));
        return first.result();
    }

private:
    std::shared_ptr<dds::Participant> participant_;
    RobotQueueLinkOptions options_;
    std::optional<dds::Writer<msg::InterventionRequest>> requests_;
    std::optional<dds::Writer<msg::AssignmentAck>> acks_;
    std::shared_ptr<QueueHub> hub_;
};

Result<std::unique_ptr<RobotQueueLink>> RobotQueueLink::start(std::shared_ptr<dds::Participant> participant,
                                                              RobotQueueLinkOptions options) {
    auto impl = std::make_unique<Impl>(std::move(participant), std::move(options));
    if (auto started = impl->start(); !started) {
        impl->stop();
        return started.error();
    }
    return std::unique_ptr<RobotQueueLink>(new RobotQueueLink(std::move(impl)));
}

RobotQueueLink::RobotQueueLink(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotQueueLink::~RobotQueueLink() {
    impl_->stop();
}
Result<void> RobotQueueLink::write(const QueueOutputs& outputs) {
    return impl_->write(outputs);
}

// ---------------------------------------------------------------- the agent

RobotQueueAgent::RobotQueueAgent(RobotQueueAgentOptions options, std::string request_prefix)
    : options_(std::move(options)),
      driver_(RobotSession(options_.robot_id, std::move(request_prefix)), fmt::format("robot '{}'", options_.robot_id),
              [this](const RobotSessionEvent& e) { report(e); }) {}

void RobotQueueAgent::report(const RobotSessionEvent& e) const {
    const auto& call = [&](const auto& callback, const auto&... args) {
        if (callback) callback(args...);
    };
    switch (e.kind) {
        case RobotSessionEvent::Kind::started: call(options_.on_active, e.assignment); break;
        case RobotSessionEvent::Kind::ended: {
            msg::Assignment ended = e.assignment;
            ended.state(msg::ASSIGNMENT_RELEASED);
            ended.outcome(e.outcome);
            call(options_.on_released, ended);
            break;
        }
        case RobotSessionEvent::Kind::operator_lost:
            spdlog::warn("robot '{}': {}; asking again", options_.robot_id, e.why);
            call(options_.on_operator_lost, e.assignment, e.request_id);
            break;
        case RobotSessionEvent::Kind::requeued:
            spdlog::warn("robot '{}': {}; asking again", options_.robot_id, e.why);
            call(options_.on_requeued, e.assignment.request_id().to_string(), e.request_id);
            break;
        case RobotSessionEvent::Kind::re_asked: spdlog::warn("robot '{}': {}", options_.robot_id, e.why); break;
        case RobotSessionEvent::Kind::taken_over: break;
    }
}

Result<std::unique_ptr<RobotQueueAgent>> RobotQueueAgent::start(std::shared_ptr<dds::Participant> participant,
                                                                RobotQueueAgentOptions options) {
    const std::string prefix = fmt::format("{}-{:x}", options.robot_id, now_ns() / 1'000'000);
    std::unique_ptr<RobotQueueAgent> agent(new RobotQueueAgent(std::move(options), prefix));
    RobotQueueLinkOptions link;
    link.robot_id = agent->options_.robot_id;
    Driver& driver = agent->driver_;
    link.on_assignment = [&driver](const msg::Assignment& a) {
        driver.post([a](RobotSession& s) { s.on_assignment(a, now_ns()); });
    };
    link.on_operator_status = [&driver](const msg::OperatorStatus& st) {
        driver.post([st](RobotSession& s) { s.on_operator_status(st, now_ns()); });
    };
    if (auto attached = driver.attach([&] { return RobotQueueLink::start(std::move(participant), std::move(link)); });
        !attached) {
        return attached.error();
    }
    driver.start_ticking(std::chrono::seconds(1));  // a stuck request is asked again with no sample arriving
    return agent;
}

RobotQueueAgent::~RobotQueueAgent() {
    driver_.stop();  // runs what was delivered; later deliveries are dropped
}

Result<std::string> RobotQueueAgent::request(const RequestSpec& spec) {
    return driver_.apply([&](RobotSession& s) { return s.request(spec, now_ns()); });
}

Result<void> RobotQueueAgent::cancel() {
    driver_.apply([](RobotSession& s) {
        s.withdraw(now_ns());
        return 0;
    });
    return success();
}

Result<void> RobotQueueAgent::ask_again() {
    if (!driver_.apply([](RobotSession& s) { return s.give_up(now_ns()); })) {
        return Error{fmt::format("robot '{}' has no session to give up", options_.robot_id)};
    }
    return success();
}

RobotQueueAgent::Phase RobotQueueAgent::phase() const {
    return driver_.read([](const RobotSession& s) { return s.phase(); });
}

}  // namespace armada::fleet
