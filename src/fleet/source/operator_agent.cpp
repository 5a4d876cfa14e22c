#include "armada/fleet/operator_agent.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <map>
#include <thread>
#include <mutex>

#include "armada/common/clock.hpp"
#include "armada/common/task_thread.hpp"
#include "armada/dds/participant.hpp"

namespace armada::fleet {

namespace fdds = eprosima::fastdds::dds;

class OperatorAgent::Impl {
public:
    explicit Impl(OperatorAgentOptions options) : options_(std::move(options)) {}

    Result<void> start();
    void stop();
    Result<void> take_over();
    Result<void> release(msg::Verdict verdict);
    Result<void> hand_back();
    void set_away(bool away);
    std::optional<msg::Assignment> session() const {
        std::lock_guard lock(mutex_);
        return active_ ? pending_ : std::nullopt;
    }
    std::uint64_t served() const {
        std::lock_guard lock(mutex_);
        return served_;
    }

private:
    void on_assignment(const msg::Assignment& a);
    void publish_status();
    void ack(const msg::Assignment& a, bool accepted);
    void end_session(const msg::Assignment& a, msg::AssignmentState how);
    // The active session and its robot's episode, or an error naming the operator.
    Result<std::pair<msg::Assignment, msg::EpisodeRef>> active_session();
    Result<void> send_events(const msg::Assignment& session, const msg::EpisodeRef& episode,
                             std::initializer_list<std::pair<msg::EpisodeEventKind, msg::Verdict>> events);
    Result<void> finish(std::initializer_list<std::pair<msg::EpisodeEventKind, msg::Verdict>> events);

    OperatorAgentOptions options_;
    std::shared_ptr<dds::Participant> participant_;
    std::optional<dds::Writer<msg::OperatorStatus>> status_writer_;
    std::optional<dds::Writer<msg::AssignmentAck>> ack_writer_;
    std::optional<dds::Writer<msg::EpisodeEvent>> event_writer_;
    std::optional<dds::Reader<msg::Assignment>> assignment_reader_;
    std::optional<dds::Reader<msg::InterventionRequest>> request_reader_;
    TaskThread thread_;

    void watch_offer();

    // An accepted offer neither republished nor activated for this long was
    // lost with its dispatcher: the operator is free again.
    static constexpr std::int64_t offer_lapse_ns = 5'000'000'000;
    std::thread watchdog_;
    std::condition_variable stop_watchdog_;
    bool stopping_ = false;

    mutable std::mutex mutex_;
    std::optional<msg::Assignment> pending_;  // accepted offer, or the session when active_
    std::int64_t offer_seen_ns_ = 0;
    bool active_ = false;
    bool away_ = false;
    std::string last_released_;  // the last session ended, and its robot
    std::string last_robot_;
    std::map<std::string, msg::InterventionRequest> requests_;  // robot -> its latest request
    std::uint64_t served_ = 0;
    std::uint64_t events_ = 0;
    bool took_over_ = false;  // in this session
};

Result<void> OperatorAgent::Impl::start() {
    if (options_.participant) {
        participant_ = options_.participant;
    } else {
        auto participant = dds::Participant::create(
            {options_.domain_id, options_.profile, "armada operator " + options_.operator_id, nullptr});
        if (!participant) {
            return participant.error();
        }
        participant_ = std::move(participant).value();
    }
    auto status = participant_->create_writer<msg::OperatorStatus>();
    auto acks = participant_->create_writer<msg::AssignmentAck>();
    auto events = participant_->create_writer<msg::EpisodeEvent>();
    if (!status || !acks || !events) {
        return !status ? status.error() : (!acks ? acks.error() : events.error());
    }
    status_writer_.emplace(std::move(status).value());
    ack_writer_.emplace(std::move(acks).value());
    event_writer_.emplace(std::move(events).value());
    dds::ReaderOptions<msg::InterventionRequest> request_options;
    request_options.on_sample = [this](const msg::InterventionRequest& r, const fdds::SampleInfo& info) {
        if (info.valid_data) {
            std::lock_guard lock(mutex_);
            requests_[r.robot_id().to_string()] = r;
        }
    };
    auto requests = participant_->create_reader<msg::InterventionRequest>(std::move(request_options));
    if (!requests) {
        return requests.error();
    }
    request_reader_.emplace(std::move(requests).value());
    dds::ReaderOptions<msg::Assignment> assignment_options;
    assignment_options.on_sample = [this](const msg::Assignment& a, const fdds::SampleInfo& info) {
        if (info.valid_data) {
            thread_.post([this, a] { on_assignment(a); });
        }
    };
    auto assignments = participant_->create_reader<msg::Assignment>(std::move(assignment_options));
    if (!assignments) {
        return assignments.error();
    }
    assignment_reader_.emplace(std::move(assignments).value());
    thread_.post([this] { publish_status(); });
    watchdog_ = std::thread([this] {
        std::unique_lock lock(mutex_);
        while (!stopping_) {
            stop_watchdog_.wait_for(lock, std::chrono::milliseconds(500));
            if (!stopping_) {
                thread_.post([this] { watch_offer(); });
            }
        }
    });
    return success();
}

void OperatorAgent::Impl::watch_offer() {
    std::optional<msg::Assignment> lapsed;
    {
        std::lock_guard lock(mutex_);
        if (pending_ && !active_ && now_ns() - offer_seen_ns_ > offer_lapse_ns) {
            lapsed = pending_;
        }
    }
    if (lapsed) {
        spdlog::warn("operator '{}': offer {} lapsed (its dispatcher is gone); idle again",
                     options_.operator_id, lapsed->assignment_id().to_string());
        end_session(*lapsed, msg::ASSIGNMENT_REVOKED);
    }
}

void OperatorAgent::Impl::publish_status() {
    msg::OperatorStatus s;
    s.operator_id(options_.operator_id);
    {
        std::lock_guard lock(mutex_);
        if (pending_) {
            s.state(msg::OPERATOR_BUSY);
            s.robot_id(pending_->robot_id());
            s.assignment_id(pending_->assignment_id());
        } else {
            s.state(away_ ? msg::OPERATOR_AWAY : msg::OPERATOR_IDLE);
            s.robot_id(last_robot_);
            s.assignment_id(last_released_);
        }
    }
    const auto count = std::min<std::size_t>(options_.tasks.size(), msg::OPERATOR_TASKS_MAX);
    s.task_count(static_cast<std::uint16_t>(count));
    for (std::size_t i = 0; i < count; ++i) {
        s.tasks()[i].name(options_.tasks[i]);
    }
    s.stamp_ns(now_ns());
    if (auto written = status_writer_->write(s); !written) {
        spdlog::error("{}", written.error().message);
    }
}

void OperatorAgent::Impl::ack(const msg::Assignment& a, bool accepted) {
    msg::AssignmentAck ack;
    ack.robot_id(a.robot_id());
    ack.party(msg::ACK_FROM_OPERATOR);
    ack.assignment_id(a.assignment_id());
    ack.sender_id(options_.operator_id);
    ack.accepted(accepted);
    ack.stamp_ns(now_ns());
    if (auto written = ack_writer_->write(ack); !written) {
        spdlog::error("{}", written.error().message);
    }
}

void OperatorAgent::Impl::on_assignment(const msg::Assignment& a) {
    const bool mine = a.operator_id() == options_.operator_id;
    std::optional<msg::Assignment> held;
    bool away = false;
    {
        std::lock_guard lock(mutex_);
        held = pending_;
        away = away_;
    }
    const bool same = held && held->assignment_id() == a.assignment_id();
    const bool live = a.state() == msg::ASSIGNMENT_OFFERED || a.state() == msg::ASSIGNMENT_ACTIVE;
    if (held && !same && live && held->robot_id() == a.robot_id()) {
        // The robot's assignment moved on (a restarted or standby dispatcher decided anew).
        end_session(*held, msg::ASSIGNMENT_REVOKED);
        held.reset();
    }
    if (!mine) {
        return;
    }
    switch (a.state()) {
        case msg::ASSIGNMENT_OFFERED:
            if (same) {
                {
                    std::lock_guard lock(mutex_);
                    offer_seen_ns_ = now_ns();
                }
                ack(a, true);  // republished: answer again, the last answer may be lost
            } else if (!held && !away) {
                {
                    std::lock_guard lock(mutex_);
                    pending_ = a;
                    active_ = false;
                    offer_seen_ns_ = now_ns();
                }
                publish_status();  // busy first, so no second offer arrives
                ack(a, true);
            } else {
                ack(a, false);
            }
            break;
        case msg::ASSIGNMENT_ACTIVE: {
            bool started = false;
            {
                std::lock_guard lock(mutex_);
                if ((same || !held) && !active_) {
                    pending_ = a;  // also a session recovered by a restarted dispatcher
                    active_ = true;
                    started = true;
                }
            }
            if (started) {
                if (!same) {
                    publish_status();
                }
                spdlog::info("operator '{}': session with robot '{}' ({})", options_.operator_id,
                             a.robot_id().to_string(), a.assignment_id().to_string());
                if (options_.on_session_start) {
                    options_.on_session_start(a);
                }
            }
            break;
        }
        case msg::ASSIGNMENT_RELEASED:
        case msg::ASSIGNMENT_REVOKED:
            if (same) {
                end_session(a, a.state());
            }
            break;
    }
}

void OperatorAgent::Impl::end_session(const msg::Assignment& a, msg::AssignmentState how) {
    {
        std::lock_guard lock(mutex_);
        if (!pending_ || pending_->assignment_id() != a.assignment_id()) {
            return;
        }
        pending_.reset();
        active_ = false;
        took_over_ = false;
        last_released_ = a.assignment_id().to_string();
        last_robot_ = a.robot_id().to_string();
    }
    publish_status();
    if (options_.on_session_end) {
        options_.on_session_end(a, how);
    }
}

Result<std::pair<msg::Assignment, msg::EpisodeRef>> OperatorAgent::Impl::active_session() {
    std::lock_guard lock(mutex_);
    if (!pending_ || !active_) {
        return Error{fmt::format("operator '{}' has no active session", options_.operator_id)};
    }
    // The assignment names the episode; one recovered by a restarted dispatcher
    // may not, and then the robot's request (seen before it was served) does.
    msg::EpisodeRef episode = pending_->episode();
    if (episode.task().size() == 0) {
        if (auto found = requests_.find(pending_->robot_id().to_string()); found != requests_.end()) {
            episode = found->second.episode();
        }
    }
    return std::pair{*pending_, episode};
}

Result<void> OperatorAgent::Impl::send_events(
    const msg::Assignment& session, const msg::EpisodeRef& episode,
    std::initializer_list<std::pair<msg::EpisodeEventKind, msg::Verdict>> events) {
    for (const auto& [kind, verdict] : events) {
        msg::EpisodeEvent e;
        e.robot_id(session.robot_id());
        e.event_id(fmt::format("{}-{}-{}", options_.operator_id, now_ns(), ++events_));
        e.episode(episode);
        e.kind(kind);
        e.verdict(verdict);
        e.source_id(options_.operator_id);
        e.stamp_ns(now_ns());
        if (auto written = event_writer_->write(e); !written) {
            return written.error();
        }
    }
    return success();
}

Result<void> OperatorAgent::Impl::take_over() {
    auto session = active_session();
    if (!session) {
        return session.error();
    }
    {
        std::lock_guard lock(mutex_);
        took_over_ = true;
    }
    return send_events(session->first, session->second, {{msg::EVENT_TAKEOVER_START, msg::VERDICT_NONE}});
}

Result<void> OperatorAgent::Impl::finish(
    std::initializer_list<std::pair<msg::EpisodeEventKind, msg::Verdict>> events) {
    auto session = active_session();
    if (!session) {
        return session.error();
    }
    bool took_over = false;
    {
        std::lock_guard lock(mutex_);
        took_over = std::exchange(took_over_, false);
    }
    if (took_over) {
        if (auto sent = send_events(session->first, session->second,
                                    {{msg::EVENT_TAKEOVER_END, msg::VERDICT_NONE}});
            !sent) {
            return sent;
        }
    }
    if (auto sent = send_events(session->first, session->second, events); !sent) {
        return sent;
    }
    {
        std::lock_guard lock(mutex_);
        ++served_;
    }
    // Idle, naming the assignment released: the dispatcher ends it.
    thread_.post([this, a = session->first] { end_session(a, msg::ASSIGNMENT_RELEASED); });
    return success();
}

Result<void> OperatorAgent::Impl::release(msg::Verdict verdict) {
    return finish({{msg::EVENT_VERDICT, verdict}});
}

Result<void> OperatorAgent::Impl::hand_back() {
    return finish({{msg::EVENT_HAND_BACK, msg::VERDICT_NONE}});
}

void OperatorAgent::Impl::set_away(bool away) {
    {
        std::lock_guard lock(mutex_);
        away_ = away;
    }
    thread_.post([this] { publish_status(); });
}

void OperatorAgent::Impl::stop() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    stop_watchdog_.notify_all();
    if (watchdog_.joinable()) {
        watchdog_.join();
    }
    assignment_reader_.reset();
    request_reader_.reset();
    thread_.stop();
    if (status_writer_) {
        // Leaving on purpose: offline at once instead of after the liveliness lease.
        msg::OperatorStatus s;
        s.operator_id(options_.operator_id);
        s.state(msg::OPERATOR_OFFLINE);
        s.stamp_ns(now_ns());
        (void)status_writer_->write(s);
        (void)status_writer_->wait_for_acknowledgments(std::chrono::seconds(2));
        (void)event_writer_->wait_for_acknowledgments(std::chrono::seconds(2));
    }
}

Result<std::unique_ptr<OperatorAgent>> OperatorAgent::start(OperatorAgentOptions options) {
    auto impl = std::make_unique<Impl>(std::move(options));
    if (auto started = impl->start(); !started) {
        impl->stop();
        return started.error();
    }
    return std::unique_ptr<OperatorAgent>(new OperatorAgent(std::move(impl)));
}

OperatorAgent::OperatorAgent(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OperatorAgent::~OperatorAgent() { impl_->stop(); }
Result<void> OperatorAgent::take_over() { return impl_->take_over(); }
Result<void> OperatorAgent::release(msg::Verdict verdict) { return impl_->release(verdict); }
Result<void> OperatorAgent::hand_back() { return impl_->hand_back(); }
void OperatorAgent::set_away(bool away) { impl_->set_away(away); }
std::optional<msg::Assignment> OperatorAgent::session() const { return impl_->session(); }
std::uint64_t OperatorAgent::sessions_served() const { return impl_->served(); }

}  // namespace armada::fleet
