#include "armada/fleet/operator_agent.hpp"

#include <fmt/format.h>

#include "armada/common/clock.hpp"
#include "armada/common/first_error.hpp"
#include "armada/dds/participant.hpp"
#include "armada/dds/profiles.hpp"

namespace armada::fleet {

namespace fdds = eprosima::fastdds::dds;

class OperatorLink::Impl {
public:
    explicit Impl(OperatorLinkOptions options) : options_(std::move(options)) {}

    Result<void> start() {
        if (options_.participant) {
            participant_ = options_.participant;
        } else {
            auto participant = dds::Participant::create({.domain_id = options_.domain_id,
                                                         .profile = options_.profile,
                                                         .name = "armada operator " + options_.operator_id,
                                                         .writes_in = dds::operator_partition(options_.operator_id),
                                                         .exclusive = true});
            if (!participant) {
                return participant.error();
            }
            participant_ = std::move(participant).value();
        }
        auto status = participant_->create_writer<msg::OperatorStatus>();
        if (!status) return status.error();
        status_.emplace(std::move(status).value());
        auto acks = participant_->create_writer<msg::AssignmentAck>();
        if (!acks) return acks.error();
        acks_.emplace(std::move(acks).value());
        auto events = participant_->create_writer<msg::EpisodeEvent>();
        if (!events) return events.error();
        events_.emplace(std::move(events).value());

        dds::ReaderOptions<msg::InterventionRequest> request_options;
        request_options.on_sample = [this](const msg::InterventionRequest& r, const fdds::SampleInfo& info) {
            if (info.valid_data && !r.withdrawn() && options_.on_request) options_.on_request(r);
        };
        auto requests = participant_->create_reader<msg::InterventionRequest>(std::move(request_options));
        if (!requests) return requests.error();
        requests_.emplace(std::move(requests).value());
        dds::ReaderOptions<msg::Assignment> assignment_options;
        assignment_options.on_sample = [this](const msg::Assignment& a, const fdds::SampleInfo& info) {
            if (info.valid_data && options_.on_assignment) options_.on_assignment(a);
        };
        auto assignments = participant_->create_reader<msg::Assignment>(std::move(assignment_options));
        if (!assignments) return assignments.error();
        assignments_.emplace(std::move(assignments).value());
        return success();
    }

    void stop() {
        assignments_.reset();
        requests_.reset();
        if (status_) {
            (void)status_->wait_for_acknowledgments(std::chrono::seconds(2));
        }
        if (events_) {
            (void)events_->wait_for_acknowledgments(std::chrono::seconds(2));
        }
    }

    Result<void> write(const OperatorOutputs& out) {
        FirstError first;
        // Events before the status: a reader that gets both in order sees the verdict first.
        for (const auto& e : out.events) first.keep(events_->write(e));
        if (out.status) first.keep(status_->write(*out.status));
        for (const auto& a : out.acks) first.keep(acks_->write(a));
        return first.result();
    }

    Result<void> write(const msg::OperatorStatus& status) { return status_->write(status); }
    std::shared_ptr<dds::Participant> participant() const { return participant_; }

private:
    OperatorLinkOptions options_;
    std::shared_ptr<dds::Participant> participant_;
    std::optional<dds::Writer<msg::OperatorStatus>> status_;
    std::optional<dds::Writer<msg::AssignmentAck>> acks_;
    std::optional<dds::Writer<msg::EpisodeEvent>> events_;
    std::optional<dds::Reader<msg::Assignment>> assignments_;
    std::optional<dds::Reader<msg::InterventionRequest>> requests_;
};

Result<std::unique_ptr<OperatorLink>> OperatorLink::start(OperatorLinkOptions options) {
    auto impl = std::make_unique<Impl>(std::move(options));
    if (auto started = impl->start(); !started) {
        impl->stop();
        return started.error();
    }
    return std::unique_ptr<OperatorLink>(new OperatorLink(std::move(impl)));
}

OperatorLink::OperatorLink(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OperatorLink::~OperatorLink() {
    impl_->stop();
}
Result<void> OperatorLink::write(const OperatorOutputs& outputs) {
    return impl_->write(outputs);
}
Result<void> OperatorLink::write(const msg::OperatorStatus& status) {
    return impl_->write(status);
}
std::shared_ptr<dds::Participant> OperatorLink::participant() const {
    return impl_->participant();
}

// ---------------------------------------------------------------- the agent

OperatorAgent::OperatorAgent(OperatorAgentOptions options)
    : options_(std::move(options)),
      driver_(
          OperatorSession(options_.operator_id, options_.tasks, now_ns(),
                          OperatorSession::offer_lapse_for(options_.participant
                                                               ? options_.participant->lease()
                                                               : dds::participant_lease_or_default(options_.profile))),
          fmt::format("operator '{}'", options_.operator_id), [this](const OperatorSessionEvent& e) { report(e); }) {}

void OperatorAgent::report(const OperatorSessionEvent& e) const {
    if (e.kind == OperatorSessionEvent::Kind::started && options_.on_session_start) {
        options_.on_session_start(e.assignment);
    } else if (e.kind == OperatorSessionEvent::Kind::ended && options_.on_session_end) {
        options_.on_session_end(e.assignment, e.how);
    }
}

Result<std::unique_ptr<OperatorAgent>> OperatorAgent::start(OperatorAgentOptions options) {
    std::unique_ptr<OperatorAgent> agent(new OperatorAgent(std::move(options)));
    OperatorLinkOptions link;
    link.operator_id = agent->options_.operator_id;
    link.domain_id = agent->options_.domain_id;
    link.profile = agent->options_.profile;
    link.participant = agent->options_.participant;
    Driver& driver = agent->driver_;
    link.on_assignment = [&driver](const msg::Assignment& a) {
        driver.post([a](OperatorSession& s) { s.on_assignment(a, now_ns()); });
    };
    link.on_request = [&driver](const msg::InterventionRequest& r) {
        driver.post([r](OperatorSession& s) { s.on_request(r); });
    };
    if (auto attached = driver.attach([&] { return OperatorLink::start(std::move(link)); }); !attached) {
        return attached.error();
    }
    driver.apply([](OperatorSession&) { return 0; });      // the first status: idle
    driver.start_ticking(std::chrono::milliseconds(500));  // offers lapse without any sample arriving
    return agent;
}

OperatorAgent::~OperatorAgent() {
    // Leaving on purpose: offline at once.
    driver_.stop([](OperatorSession& s, OperatorLink& link) { (void)link.write(s.offline(now_ns())); });
}

Result<void> OperatorAgent::take_over() {
    return driver_.apply([](OperatorSession& s) { return s.take_over(now_ns()); });
}

Result<void> OperatorAgent::release(msg::Verdict verdict) {
    return driver_.apply([verdict](OperatorSession& s) { return s.release(verdict, now_ns()); });
}

Result<void> OperatorAgent::hand_back() {
    return driver_.apply([](OperatorSession& s) { return s.hand_back(now_ns()); });
}

void OperatorAgent::set_away(bool away) {
    driver_.apply([away](OperatorSession& s) {
        s.set_away(away, now_ns());
        return 0;
    });
}

std::optional<msg::Assignment> OperatorAgent::session() const {
    return driver_.read([](const OperatorSession& s) { return s.session(); });
}

bool OperatorAgent::taken_over() const {
    return driver_.read([](const OperatorSession& s) { return s.taken_over(); });
}

bool OperatorAgent::away() const {
    return driver_.read([](const OperatorSession& s) { return s.away(); });
}

std::uint64_t OperatorAgent::sessions_served() const {
    return driver_.read([](const OperatorSession& s) { return s.sessions_served(); });
}

}  // namespace armada::fleet
