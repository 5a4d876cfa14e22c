#include "armada/dispatch/dispatch_service.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/common/first_error.hpp"
#include "armada/dds/heartbeat.hpp"
#include "armada/dds/participant.hpp"
#include "armada/dds/profiles.hpp"
#include "armada/dispatch/dispatcher.hpp"

namespace armada::dispatch {

namespace fdds = eprosima::fastdds::dds;

namespace {

constexpr auto loop_period = std::chrono::milliseconds(50);
constexpr std::int64_t status_period_ns = 1'000'000'000;

std::int64_t seconds_to_ns(double s) {
    return static_cast<std::int64_t>(s * 1e9);
}

}  // namespace

class DispatchService::Impl {
public:
    explicit Impl(const config::DispatchConfig& config)
        : config_(config), started_ns_(now_ns()), dispatcher_(options(config, started_ns_)) {}

    Result<void> start();
    void stop();
    std::uint64_t forged_samples() const;
    const LoopWatch& loops() const { return loops_; }
    msg::DispatchStatus status() const {
        std::lock_guard lock(status_mutex_);
        return last_status_;
    }

private:
    using Event = std::function<void(Dispatcher&, std::int64_t now)>;

    static DispatcherOptions options(const config::DispatchConfig& c, std::int64_t started_ns) {
        DispatcherOptions o;
        o.dispatcher_id = c.dispatcher_id;
        o.instance = fmt::format("{}.{:x}", c.dispatcher_id, started_ns / 1'000'000);
        o.policy = c.policy;
        o.ageing_per_s = c.ageing_per_s;
        o.ack_timeout_ns = seconds_to_ns(c.ack_timeout_s);
        o.republish_ns = seconds_to_ns(c.republish_period_s);
        o.ending_for_ns = dds::participant_lease_or_default(c.common.dds.profile).count() + 2'000'000'000;
        o.robots = {c.robots.begin(), c.robots.end()};
        o.tasks = {c.tasks.begin(), c.tasks.end()};
        return o;
    }

    void post(Event event) {
        {
            std::lock_guard lock(mutex_);
            events_.push_back(std::move(event));
        }
        wakeup_.notify_one();
    }
    void loop();
    void update_role(std::int64_t now);
    void publish_heartbeat(msg::ServiceState state);

    config::DispatchConfig config_;
    std::int64_t started_ns_;
    Dispatcher dispatcher_;  // only the loop thread touches it

    std::shared_ptr<dds::Participant> participant_;
    std::optional<dds::Writer<msg::Assignment>> assignment_writer_;
    std::optional<dds::Writer<msg::DispatchStatus>> status_writer_;
    std::optional<dds::Heartbeat> service_status_;
    std::optional<dds::Reader<msg::InterventionRequest>> request_reader_;
    std::optional<dds::Reader<msg::OperatorStatus>> operator_reader_;
    std::optional<dds::Reader<msg::AssignmentAck>> ack_reader_;
    std::optional<dds::Reader<msg::Assignment>> assignment_reader_;
    std::optional<dds::Reader<msg::ServiceStatus>> heartbeat_reader_;

    std::mutex mutex_;
    std::condition_variable wakeup_;
    std::deque<Event> events_;
    bool stopping_ = false;
    LoopWatch loops_;
    std::size_t watched_ = loops_.add("dispatch");
    std::thread thread_;

    // Listener-thread bookkeeping: which key an instance or writer stands for.
    std::mutex keys_mutex_;
    std::map<fdds::InstanceHandle_t, std::string> request_robots_;
    std::map<fdds::InstanceHandle_t, std::string> operator_instances_;
    std::map<fdds::InstanceHandle_t, std::set<std::string>> operator_writers_;  // each id under its newest writer
    std::map<std::string, msg::OperatorStatus> operator_statuses_;              // the newest of each operator
    std::int64_t primary_heartbeat_ns_ = 0;  // standby: the primary's last heartbeat (keys_mutex_)
    fdds::InstanceHandle_t primary_instance_;
    bool primary_gone_ = false;

    mutable std::mutex status_mutex_;
    std::uint64_t forged_before_stop_ = 0;  // the readers' forged counts, kept when they go
    msg::DispatchStatus last_status_;
    std::uint64_t status_count_ = 0;  // loop thread: a metrics line every 10 statuses
};

Result<void> DispatchService::Impl::start() {
    auto participant = dds::Participant::create({.domain_id = config_.common.dds.domain_id,
                                                 .profile = config_.common.dds.profile,
                                                 .name = fmt::format("armada dispatch {}", config_.dispatcher_id),
                                                 .writes_in = std::string(dds::dispatch_partition)});
    if (!participant) {
        return participant.error();
    }
    participant_ = std::move(participant).value();
    dds::WriterOptions assignment_options;
    const int strength = config_.ownership_strength;
    assignment_options.adjust_qos = [strength](fdds::DataWriterQos& qos) {
        qos.ownership_strength().value = static_cast<std::uint32_t>(strength);
    };
    auto assignments = participant_->create_writer<msg::Assignment>(assignment_options);
    if (!assignments) {
        return assignments.error();
    }
    assignment_writer_.emplace(std::move(assignments).value());
    auto statuses = participant_->create_writer<msg::DispatchStatus>();
    if (!statuses) {
        return statuses.error();
    }
    status_writer_.emplace(std::move(statuses).value());
    auto heartbeats = participant_->create_writer<msg::ServiceStatus>();
    if (!heartbeats) {
        return heartbeats.error();
    }
    service_status_.emplace(std::move(heartbeats).value(), config_.dispatcher_id, "dispatch", started_ns_);
    publish_heartbeat(msg::SERVICE_STARTING);

    dds::ReaderOptions<msg::InterventionRequest> request_options;
    request_options.on_sample = [this](const msg::InterventionRequest& r, const fdds::SampleInfo& info) {
        std::string robot;
        {
            std::lock_guard lock(keys_mutex_);
            if (info.valid_data) {
                request_robots_[info.instance_handle] = r.robot_id().to_string();
            } else if (auto found = request_robots_.find(info.instance_handle); found != request_robots_.end()) {
                robot = found->second;
            }
        }
        if (info.valid_data && !r.withdrawn()) {
            post([r](Dispatcher& d, std::int64_t now) { d.on_request(r, now); });
        } else if (info.valid_data) {
            post([r](Dispatcher& d, std::int64_t now) { d.on_request_withdrawn(r, now); });
        } else if (!robot.empty()) {  // its writer is gone
            post([robot](Dispatcher& d, std::int64_t now) { d.on_request_gone(robot, now); });
        }
    };
    dds::ReaderOptions<msg::OperatorStatus> operator_options;
    // Posted under keys_mutex_: statuses and liveliness come on different Fast DDS threads, and the dispatcher
    // must see them in the order they were seen here.
    operator_options.on_sample = [this](const msg::OperatorStatus& s, const fdds::SampleInfo& info) {
        std::lock_guard lock(keys_mutex_);
        if (!info.valid_data) {
            if (auto found = operator_instances_.find(info.instance_handle); found != operator_instances_.end()) {
                post([gone = found->second](Dispatcher& d, std::int64_t now) { d.on_operator_gone(gone, now); });
            }
            return;
        }
        const std::string id = s.operator_id().to_string();
        operator_instances_[info.instance_handle] = id;
        operator_statuses_[id] = s;
        // Another writer spoke for this id before: the operator's process restarted, and its sessions went
        // with the old one. Only the newest writer is kept, so the map stays small.
        bool restarted = false;
        for (auto it = operator_writers_.begin(); it != operator_writers_.end();) {
            if (it->first != info.publication_handle) restarted |= it->second.erase(id) > 0;
            it = it->second.empty() ? operator_writers_.erase(it) : std::next(it);
        }
        operator_writers_[info.publication_handle].insert(id);
        if (restarted) {
            post([id](Dispatcher& d, std::int64_t now) { d.on_operator_restarted(id, now); });
        }
        post([s](Dispatcher& d, std::int64_t now) { d.on_operator_status(s, now); });
    };
    operator_options.on_liveliness_changed = [this](const fdds::LivelinessChangedStatus& s) {
        std::lock_guard lock(keys_mutex_);
        const auto found = operator_writers_.find(s.last_publication_handle);
        if (s.alive_count_change == 0 || found == operator_writers_.end()) {
            return;
        }
        for (const auto& id : found->second) {
            if (s.alive_count_change < 0) {
                // Lost: not alive any more, or gone with its participant (the lease).
                post([id](Dispatcher& d, std::int64_t now) { d.on_operator_gone(id, now); });
            } else {
                // Alive again (a process that stalled, a network that came back): it sends nothing new while
                // its status stays the same, so its last one counts again.
                post([status = operator_statuses_.at(id)](Dispatcher& d, std::int64_t now) {
                    d.on_operator_status(status, now);
                });
            }
        }
    };
    dds::ReaderOptions<msg::AssignmentAck> ack_options;
    ack_options.on_sample = [this](const msg::AssignmentAck& a, const fdds::SampleInfo& info) {
        if (info.valid_data) {
            post([a](Dispatcher& d, std::int64_t now) { d.on_ack(a, now); });
        }
    };
    dds::ReaderOptions<msg::Assignment> assignment_reader_options;
    assignment_reader_options.on_sample = [this](const msg::Assignment& a, const fdds::SampleInfo& info) {
        if (info.valid_data) {
            post([a](Dispatcher& d, std::int64_t now) { d.on_assignment(a, now); });
        }
    };

    // Acks and operators first: a replayed request then meets what is known about it.
    auto acks = participant_->create_reader<msg::AssignmentAck>(std::move(ack_options));
    auto operators = participant_->create_reader<msg::OperatorStatus>(std::move(operator_options));
    auto others = participant_->create_reader<msg::Assignment>(std::move(assignment_reader_options));
    auto requests = participant_->create_reader<msg::InterventionRequest>(std::move(request_options));
    if (auto created = first_error(acks, operators, others, requests); !created) {
        return created;
    }
    ack_reader_.emplace(std::move(acks).value());
    operator_reader_.emplace(std::move(operators).value());
    assignment_reader_.emplace(std::move(others).value());
    request_reader_.emplace(std::move(requests).value());
    if (!config_.standby_for.empty()) {
        dds::ReaderOptions<msg::ServiceStatus> heartbeat_options;
        heartbeat_options.on_sample = [this](const msg::ServiceStatus& s, const fdds::SampleInfo& info) {
            std::lock_guard lock(keys_mutex_);
            if (info.valid_data && s.service_id() == config_.standby_for && s.kind() == "dispatch") {
                primary_heartbeat_ns_ = now_ns();
                primary_instance_ = info.instance_handle;
                primary_gone_ = s.state() == msg::SERVICE_STOPPING;
            } else if (!info.valid_data && info.instance_handle == primary_instance_) {
                primary_gone_ = true;  // its heartbeat lost its writer or was disposed
            }
        };
        auto heartbeat_reader = participant_->create_reader<msg::ServiceStatus>(std::move(heartbeat_options));
        if (!heartbeat_reader) {
            return heartbeat_reader.error();
        }
        heartbeat_reader_.emplace(std::move(heartbeat_reader).value());
    }
    thread_ = std::thread([this] { loop(); });
    spdlog::info(
        "dispatcher '{}' on domain {} ({}): policy {}, {}; collecting the durable state "
        "for {} s",
        config_.dispatcher_id, config_.common.dds.domain_id, config_.common.dds.profile,
        config::name_of(config::dispatch_policies, config_.policy),
        config_.standby_for.empty() ? fmt::format("primary (ownership strength {})", config_.ownership_strength)
                                    : fmt::format("hot standby for '{}' (ownership strength {})", config_.standby_for,
                                                  config_.ownership_strength),
        config_.recovery_window_s);
    return success();
}

void DispatchService::Impl::update_role(std::int64_t now) {
    const bool recovered = now - started_ns_ >= seconds_to_ns(config_.recovery_window_s);
    bool decide = recovered;
    if (!config_.standby_for.empty()) {
        std::lock_guard lock(keys_mutex_);
        const std::int64_t last = primary_heartbeat_ns_ > 0 ? primary_heartbeat_ns_ : started_ns_;
        decide = recovered && (primary_gone_ || now - last > seconds_to_ns(config_.takeover_after_s));
    }
    if (decide != dispatcher_.deciding()) {
        spdlog::info("dispatcher '{}' {}", config_.dispatcher_id,
                     decide ? (config_.standby_for.empty() ? "deciding" : "taking over: the primary is gone")
                            : "standing by: the primary is back");
        dispatcher_.set_deciding(decide, now);
    }
}

void DispatchService::Impl::loop() {
    std::int64_t last_status = 0;
    std::deque<Event> batch;
    while (true) {
        loops_.beat(watched_);
        {
            std::unique_lock lock(mutex_);
            wakeup_.wait_for(lock, loop_period, [this] { return stopping_ || !events_.empty(); });
            if (stopping_) {
                return;
            }
            batch.swap(events_);
        }
        const std::int64_t now = now_ns();
        for (auto& event : batch) {
            event(dispatcher_, now);
        }
        batch.clear();
        update_role(now);
        dispatcher_.tick(now);
        for (const auto& assignment : dispatcher_.take_outputs()) {
            if (auto written = assignment_writer_->write(assignment); !written) {
                spdlog::error("{}", written.error().message);
            }
        }
        if (now - last_status >= status_period_ns) {
            last_status = now;
            auto status = dispatcher_.status(now);
            if (!dispatcher_.deciding() && now - started_ns_ < seconds_to_ns(config_.recovery_window_s)) {
                status.role(msg::DISPATCHER_RECOVERING);
            }
            {
                std::lock_guard lock(status_mutex_);
                last_status_ = status;
            }
            (void)status_writer_->write(status);
            publish_heartbeat(msg::SERVICE_RUNNING);
            if (++status_count_ % 10 == 0) {
                spdlog::info(
                    "queue {}, offered {}, active {}; operators idle {} busy {} offline {} "
                    "(occupancy {:.0f} %); served {}, reassigned {}, rejected {}; wait "
                    "p50 {:.1f} ms p99 {:.1f} ms",
                    status.queue_length(), status.offered(), status.active(), status.operators_idle(),
                    status.operators_busy(), status.operators_offline(), status.occupancy() * 100.0F, status.served(),
                    status.reassignments(), status.rejected_requests(), status.wait_p50_ms(), status.wait_p99_ms());
            }
        }
    }
}

void DispatchService::Impl::publish_heartbeat(msg::ServiceState state) {
    (void)service_status_->publish(state);
}

std::uint64_t DispatchService::Impl::forged_samples() const {
    std::lock_guard lock(status_mutex_);
    std::uint64_t forged = forged_before_stop_;
    const auto add = [&](const auto& reader) {
        if (reader) forged += reader->counters().forged;
    };
    add(request_reader_);
    add(operator_reader_);
    add(ack_reader_);
    add(assignment_reader_);
    add(heartbeat_reader_);
    return forged;
}

void DispatchService::Impl::stop() {
    {
        const std::uint64_t forged = forged_samples();
        std::lock_guard lock(status_mutex_);
        forged_before_stop_ = forged;
    }
    request_reader_.reset();
    operator_reader_.reset();
    ack_reader_.reset();
    assignment_reader_.reset();
    heartbeat_reader_.reset();
    {
        std::lock_guard lock(mutex_);
        if (stopping_) {
            return;
        }
        stopping_ = true;
    }
    wakeup_.notify_all();
    if (thread_.joinable()) {
        thread_.join();
    }
    if (service_status_) {
        publish_heartbeat(msg::SERVICE_STOPPING);
        service_status_->flush();
    }
    if (assignment_writer_) {
        (void)assignment_writer_->wait_for_acknowledgments(std::chrono::seconds(2));
    }
}

Result<std::unique_ptr<DispatchService>> DispatchService::start(const config::DispatchConfig& config) {
    auto impl = std::make_unique<Impl>(config);
    if (auto started = impl->start(); !started) {
        impl->stop();
        return started.error();
    }
    return std::unique_ptr<DispatchService>(new DispatchService(std::move(impl)));
}

DispatchService::DispatchService(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DispatchService::~DispatchService() {
    stop();
}
void DispatchService::stop() {
    impl_->stop();
}
const LoopWatch& DispatchService::loops() const {
    return impl_->loops();
}
std::uint64_t DispatchService::forged_samples() const {
    return impl_->forged_samples();
}

msg::DispatchStatus DispatchService::status() const {
    return impl_->status();
}

}  // namespace armada::dispatch
