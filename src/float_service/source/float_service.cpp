#include "armada/float_service/float_service.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/common/first_error.hpp"
#include "armada/dds/heartbeat.hpp"
#include "armada/dds/participant.hpp"
#include "armada/float_service/calibration_book.hpp"
#include "armada/float_service/library_cache.hpp"
#include "armada/float_service/robot_monitor.hpp"

namespace armada::float_service {

namespace fc = float_core;
namespace fdds = eprosima::fastdds::dds;

namespace {

constexpr std::size_t inbox_limit = 8192;
constexpr std::size_t sessions_kept = 32;  // per robot: verdicts come at a session's end
constexpr std::size_t parked_kept = 64;    // per robot
// How long a person's verdict waits for the session it names: after a
// restart the operators' durable events may arrive before the dispatcher's.
constexpr std::int64_t parked_for_ns = 30'000'000'000;
constexpr auto heartbeat_period = std::chrono::seconds(1);

std::vector<fc::DetectorSpec> detector_specs(const config::FloatServiceConfig& config) {
    std::vector<fc::DetectorSpec> specs;
    for (const auto& d : config.detectors) {
        fc::DetectorSpec spec;
        spec.name = d.name;
        switch (d.kind) {
            case config::DetectorKind::float_ot: spec.kind = fc::DetectorKind::float_ot; break;
            case config::DetectorKind::stac: spec.kind = fc::DetectorKind::stac; break;
            case config::DetectorKind::nearest_neighbour: spec.kind = fc::DetectorKind::nearest_neighbour; break;
        }
        spec.rewind_ratio = d.rewind_ratio;
        auto& o = spec.float_options;
        o.sinkhorn.epsilon = d.epsilon;
        o.sinkhorn.max_iterations = d.max_iterations;
        o.sinkhorn.tolerance = d.tolerance;
        o.fast_tolerance = d.fast_tolerance;
        o.budget = std::chrono::microseconds(static_cast<std::int64_t>(d.budget_ms * 1000.0));
        o.selection = d.expert_selection == config::ExpertSelection::minimum ? fc::ExpertSelection::minimum
                                                                             : fc::ExpertSelection::balanced_argmin;
        o.precision = d.precision == config::Precision::reference ? fc::Precision::reference : fc::Precision::fast;
        o.stride = d.stride;
        specs.push_back(std::move(spec));
    }
    return specs;
}

}  // namespace

class FloatService::Impl {
public:
    explicit Impl(const config::FloatServiceConfig& config)
        : config_(config),
          started_ns_(now_ns()),
          replay_age_ns_(static_cast<std::int64_t>(config.replay_age_ms * 1e6)),
          libraries_(config.libraries, config.library_root),
          allowed_robots_(config.robots.begin(), config.robots.end()) {}

    Result<void> start();
    void stop();
    ServiceSummary summary() const;
    const LoopWatch& loops() const { return loops_; }

private:
    struct Slot {
        std::unique_ptr<RobotMonitor> monitor;
        std::vector<Work> inbox;
        std::size_t overflow = 0;
        bool scheduled = false;
        std::vector<msg::DetectorStatus> status;
        RobotMonitor::Totals totals;
    };

    void on_embedding(const msg::PolicyEmbedding& sample, const fdds::SampleInfo& info);
    void on_event(const msg::EpisodeEvent& event, const fdds::SampleInfo& info);
    void on_assignment(const msg::Assignment& assignment);
    bool entitled(const msg::EpisodeEvent& event) const;  // under sessions_mutex_
    void refuse(const msg::EpisodeEvent& event);          // under sessions_mutex_
    void expire_parked_events(std::int64_t now);
    void enqueue(const std::string& robot_id, Work work);
    bool admit(const std::string& robot_id);
    void work_loop(std::size_t watched);
    void heartbeat_loop(std::size_t watched);
    void publish(const MonitorOutputs& outputs);
    void journal_acknowledged_alerts(std::chrono::milliseconds wait);
    void publish_threshold(const fc::CalibrationKey& key, const fc::Calibration& calibration);
    void publish_heartbeat(msg::ServiceState state);
    void service_problem(const std::string& message);

    config::FloatServiceConfig config_;
    std::int64_t started_ns_;
    std::int64_t replay_age_ns_;
    LibraryCache libraries_;
    std::unique_ptr<CalibrationBook> calibrations_;
    std::unique_ptr<AlertJournal> raised_alerts_;
    // Alerts written, journalled once their readers acknowledged them; under mutex_.
    std::deque<std::pair<msg::FailureAlert, std::int64_t>> unjournalled_;
    std::mutex journal_mutex_;             // one journalling at a time: workers, the status tick, stop
    std::uint64_t unrecorded_alerts_ = 0;  // under journal_mutex_
    MonitorSettings monitor_settings_;
    std::set<std::string> allowed_robots_;

    std::shared_ptr<dds::Participant> participant_;
    std::optional<dds::Writer<msg::FloatIndex>> index_writer_;
    std::optional<dds::Writer<msg::FailureAlert>> alert_writer_;
    std::optional<dds::Writer<msg::ThresholdState>> threshold_writer_;
    std::optional<dds::Writer<msg::DetectorStatus>> status_writer_;
    std::optional<dds::Heartbeat> service_status_;
    std::optional<dds::Reader<msg::PolicyEmbedding>> embedding_reader_;
    std::optional<dds::Reader<msg::EpisodeEvent>> event_reader_;
    std::optional<dds::Reader<msg::Assignment>> assignment_reader_;

    // The dispatchers' sessions: robot -> (assignment, operator), newest last;
    // a person's verdicts and takeovers not (yet) entitled, until their expiry.
    mutable std::mutex sessions_mutex_;
    std::map<std::string, std::deque<std::pair<std::string, std::string>>> sessions_;
    std::map<std::string, std::deque<std::pair<msg::EpisodeEvent, std::int64_t>>> parked_;
    std::uint64_t refused_verdicts_ = 0;
    std::set<std::string> refused_logged_;

    mutable std::mutex mutex_;
    std::condition_variable work_ready_;
    std::condition_variable heartbeat_wakeup_;
    std::map<std::string, Slot> robots_;
    std::deque<std::string> ready_;
    bool stopping_ = false;
    LoopWatch loops_;
    std::vector<std::thread> workers_;
    std::thread heartbeat_;

    // Service-level, under mutex_.
    std::uint64_t unknown_robot_samples_ = 0;
    std::uint64_t undecodable_samples_ = 0;
    std::string library_problem_;  // the latest unusable library
    std::string unknown_robots_note_;
    std::string undecodable_note_;
    bool degraded_ = false;
};

Result<void> FloatService::Impl::start() {
    monitor_settings_.service_id = config_.service_id;
    monitor_settings_.detectors = detector_specs(config_);
    monitor_settings_.false_alarm_margin = config_.false_alarm_margin;
    for (std::size_t d = 0; d < config_.detectors.size(); ++d) {
        if (config_.detectors[d].name == config_.alert_when) {
            monitor_settings_.alert_detector = static_cast<int>(d);
        }
    }
    auto book = CalibrationBook::open(config_.state_file, config_.delta_initial, config_.delta_step,
                                      config_.calibration_frozen);
    if (!book) {
        return config_error(fmt::format("calibration.state_file: {}", book.error().message));
    }
    calibrations_ = std::move(book).value();
    if (!config_.calibration_frozen) {  // an evaluation changes no file
        auto journal = AlertJournal::open(AlertJournal::beside(config_.state_file));
        if (!journal) {
            return config_error(fmt::format("calibration.state_file: {}", journal.error().message));
        }
        raised_alerts_ = std::move(journal).value();
        if (raised_alerts_->skipped_lines() > 0) {
            spdlog::warn("alert journal {}: skipped {} unreadable line(s) (torn by a crash?)", raised_alerts_->path(),
                         raised_alerts_->skipped_lines());
        }
        monitor_settings_.raised_alerts = raised_alerts_.get();
    }
    monitor_settings_.libraries = &libraries_;
    monitor_settings_.calibrations = calibrations_.get();
    monitor_settings_.on_service_problem = [this](const std::string& message) { service_problem(message); };

    auto participant = dds::Participant::create({.domain_id = config_.common.dds.domain_id,
                                                 .profile = config_.common.dds.profile,
                                                 .name = fmt::format("armada float {}", config_.service_id),
                                                 .writes_in = std::string(dds::float_partition)});
    if (!participant) {
        return participant.error();
    }
    participant_ = std::move(participant).value();
    auto index_writer = participant_->create_writer<msg::FloatIndex>();
    auto alert_writer = participant_->create_writer<msg::FailureAlert>();
    auto threshold_writer = participant_->create_writer<msg::ThresholdState>();
    auto status_writer = participant_->create_writer<msg::DetectorStatus>();
    auto heartbeat_writer = participant_->create_writer<msg::ServiceStatus>();
    if (auto created = first_error(index_writer, alert_writer, threshold_writer, status_writer, heartbeat_writer);
        !created) {
        return created;
    }
    index_writer_.emplace(std::move(index_writer).value());
    alert_writer_.emplace(std::move(alert_writer).value());
    threshold_writer_.emplace(std::move(threshold_writer).value());
    status_writer_.emplace(std::move(status_writer).value());
    service_status_.emplace(std::move(heartbeat_writer).value(), config_.service_id, "float", started_ns_);

    // Late joiners see every known calibration, and every change after.
    calibrations_->set_on_change([this](const fc::CalibrationKey& key, const fc::Calibration& calibration) {
        publish_threshold(key, calibration);
    });
    for (const auto& [key, calibration] : calibrations_->snapshot()) {
        publish_threshold(key, calibration);
    }
    publish_heartbeat(msg::SERVICE_STARTING);
    // Configured libraries load now: a broken one is reported at start, and
    // the first sample does not wait for the load.
    for (const auto& library : config_.libraries) {
        const auto lookup = libraries_.get(library.task, library.policy_version);
        if (!lookup.library) {
            service_problem(lookup.error);
        }
    }

    // Every slot before any loop beats (LoopWatch::add is not thread-safe).
    std::vector<std::size_t> watched;
    for (int i = 0; i < config_.workers; ++i) {
        watched.push_back(loops_.add(fmt::format("evaluation worker {}", i + 1)));
    }
    const std::size_t status_watched = loops_.add("status");
    for (const std::size_t slot : watched) {
        workers_.emplace_back([this, slot] { work_loop(slot); });
    }
    heartbeat_ = std::thread([this, status_watched] { heartbeat_loop(status_watched); });

    // The sessions a person's verdict must name (parked until its session arrives).
    dds::ReaderOptions<msg::Assignment> assignment_options;
    assignment_options.on_sample = [this](const msg::Assignment& a, const fdds::SampleInfo& info) {
        if (info.valid_data) on_assignment(a);
    };
    auto assignment_reader = participant_->create_reader<msg::Assignment>(std::move(assignment_options));
    if (!assignment_reader) {
        return assignment_reader.error();
    }
    assignment_reader_.emplace(std::move(assignment_reader).value());
    dds::ReaderOptions<msg::EpisodeEvent> event_options;
    event_options.on_sample = [this](const msg::EpisodeEvent& e, const fdds::SampleInfo& info) { on_event(e, info); };
    auto event_reader = participant_->create_reader<msg::EpisodeEvent>(std::move(event_options));
    if (!event_reader) {
        return event_reader.error();
    }
    event_reader_.emplace(std::move(event_reader).value());
    dds::ReaderOptions<msg::PolicyEmbedding> embedding_options;
    embedding_options.on_sample = [this](const msg::PolicyEmbedding& s, const fdds::SampleInfo& info) {
        on_embedding(s, info);
    };

    auto embedding_reader = participant_->create_reader<msg::PolicyEmbedding>(std::move(embedding_options));
    if (!embedding_reader) {
        return embedding_reader.error();
    }
    embedding_reader_.emplace(std::move(embedding_reader).value());
    spdlog::info(
        "FLOAT service '{}' running on domain {} ({}): {} detector(s), alerts from {}, "
        "{} configured libraries, {} workers, calibration in {}{}",
        config_.service_id, config_.common.dds.domain_id, config_.common.dds.profile, config_.detectors.size(),
        config_.alert_when, config_.libraries.size(), config_.workers, config_.state_file,
        config_.calibration_frozen ? " (frozen: verdicts change nothing)" : "");
    publish_heartbeat(msg::SERVICE_RUNNING);
    return success();
}

bool FloatService::Impl::admit(const std::string& robot_id) {
    // Called under mutex_.
    const char* refusal = nullptr;
    if (robot_id.empty()) {
        refusal = "an empty robot_id";
    } else if (!allowed_robots_.empty() && !allowed_robots_.contains(robot_id)) {
        refusal = "a robot not in the configuration's 'robots' list";
    } else if (!robots_.contains(robot_id) && robots_.size() >= static_cast<std::size_t>(config_.max_robots)) {
        refusal = "a robot beyond max_robots";
    }
    if (refusal == nullptr) {
        return true;
    }
    if (++unknown_robot_samples_ == 1 || unknown_robot_samples_ % 1000 == 0) {
        spdlog::warn("ignored a sample from {} ('{}'); {} such samples so far", refusal, robot_id,
                     unknown_robot_samples_);
    }
    unknown_robots_note_ = fmt::format("{} sample(s) from unknown robots, latest '{}' ({})", unknown_robot_samples_,
                                       robot_id.substr(0, 64), refusal);
    return false;
}

void FloatService::Impl::on_embedding(const msg::PolicyEmbedding& sample, const fdds::SampleInfo& info) {
    if (!info.valid_data) {
        return;  // a robot's writer went away; its episode state stays for its verdicts
    }
    // Older than replay_age_ms on arrival: durable history being replayed (a
    // restart, a reconnect), not live. Compares the robot's clock with ours.
    const bool historical = info.reception_timestamp.to_ns() - info.source_timestamp.to_ns() > replay_age_ns_;
    enqueue(sample.robot_id().to_string(), EmbeddingWork{sample, historical});
}

void FloatService::Impl::on_event(const msg::EpisodeEvent& event, const fdds::SampleInfo& info) {
    if (!info.valid_data) {
        return;
    }
    // A person's verdict changes the calibration, a takeover keeps an episode out of it.
    if (event.kind() == msg::EVENT_VERDICT || event.kind() == msg::EVENT_TAKEOVER_START) {
        std::lock_guard lock(sessions_mutex_);
        if (!entitled(event)) {
            auto& parked = parked_[event.robot_id().to_string()];
            parked.emplace_back(event, now_ns() + parked_for_ns);
            if (parked.size() > parked_kept) {
                refuse(parked.front().first);
                parked.pop_front();
            }
            return;
        }
    }
    enqueue(event.robot_id().to_string(), EventWork{event});
}

void FloatService::Impl::on_assignment(const msg::Assignment& a) {
    if (a.state() != msg::ASSIGNMENT_ACTIVE && a.state() != msg::ASSIGNMENT_RELEASED) {
        return;
    }
    const std::string robot = a.robot_id().to_string();
    std::vector<msg::EpisodeEvent> now_entitled;
    {
        std::lock_guard lock(sessions_mutex_);
        auto& sessions = sessions_[robot];
        const std::pair<std::string, std::string> session{a.assignment_id().to_string(), a.operator_id().to_string()};
        if (std::find(sessions.begin(), sessions.end(), session) == sessions.end()) {
            sessions.push_back(session);
            if (sessions.size() > sessions_kept) sessions.pop_front();
        }
        if (auto parked = parked_.find(robot); parked != parked_.end()) {
            auto& events = parked->second;
            for (auto it = events.begin(); it != events.end();) {
                if (entitled(it->first)) {
                    now_entitled.push_back(it->first);
                    it = events.erase(it);
                } else {
                    ++it;
                }
            }
        }
    }
    for (auto& event : now_entitled) {
        enqueue(robot, EventWork{std::move(event)});
    }
}

// The robot's own (its success check), an operator's in a session the
// dispatcher gave it, or a reviewer's. The sender's id is its partition's
// (SourceGuard), so no one acts in another's name.
bool FloatService::Impl::entitled(const msg::EpisodeEvent& event) const {
    const std::string source = event.source_id().to_string();
    const std::string robot = event.robot_id().to_string();
    if (source == robot ||
        std::find(config_.reviewers.begin(), config_.reviewers.end(), source) != config_.reviewers.end()) {
        return true;
    }
    const std::string assignment = event.assignment_id().to_string();
    const auto found = sessions_.find(robot);
    return !assignment.empty() && found != sessions_.end() &&
           std::find(found->second.begin(), found->second.end(), std::pair{assignment, source}) != found->second.end();
}

void FloatService::Impl::refuse(const msg::EpisodeEvent& event) {
    ++refused_verdicts_;
    const std::string source = event.source_id().to_string();
    if (refused_logged_.insert(source).second) {
        const std::string assignment = event.assignment_id().to_string();
        spdlog::warn(
            "refused a {} from '{}' on robot '{}' ({}): neither a session the dispatcher gave them with the robot "
            "nor a reviewer's (float.yaml 'reviewers'); further refusals from '{}' are counted, not logged",
            event.kind() == msg::EVENT_VERDICT ? "verdict" : "takeover", source, event.robot_id().to_string(),
            assignment.empty() ? "outside any session" : "session " + assignment, source);
    }
}

void FloatService::Impl::expire_parked_events(std::int64_t now) {
    std::lock_guard lock(sessions_mutex_);
    for (auto& [robot, events] : parked_) {
        while (!events.empty() && events.front().second <= now) {
            refuse(events.front().first);
            events.pop_front();
        }
    }
}

void FloatService::Impl::enqueue(const std::string& robot_id, Work work) {
    std::lock_guard lock(mutex_);
    if (stopping_ || !admit(robot_id)) {
        return;
    }
    auto [it, created] = robots_.try_emplace(robot_id);
    Slot& slot = it->second;
    if (created) {
        slot.monitor = std::make_unique<RobotMonitor>(robot_id, monitor_settings_);
        spdlog::info("robot '{}' seen", robot_id);
    }
    if (slot.inbox.size() >= inbox_limit) {
        ++slot.overflow;
        return;
    }
    slot.inbox.push_back(std::move(work));
    if (!slot.scheduled) {
        slot.scheduled = true;
        ready_.push_back(robot_id);
        work_ready_.notify_one();
    }
}

void FloatService::Impl::work_loop(std::size_t watched) {
    std::vector<Work> batch;
    std::unique_lock lock(mutex_);
    while (true) {
        loops_.beat(watched);
        if (!work_ready_.wait_for(lock, std::chrono::seconds(1), [this] { return stopping_ || !ready_.empty(); })) {
            continue;  // idle
        }
        if (ready_.empty()) {
            return;  // stopping, and everything received is done
        }
        const std::string robot_id = ready_.front();
        ready_.pop_front();
        Slot& slot = robots_.at(robot_id);  // map nodes are stable; only this worker owns the slot now
        batch.clear();
        batch.swap(slot.inbox);
        const std::size_t overflow = std::exchange(slot.overflow, 0);
        lock.unlock();

        if (overflow > 0) {
            slot.monitor->count_problem(
                InputProblem::queue_overflow,
                fmt::format("{} sample(s) dropped: more than {} were waiting for evaluation", overflow, inbox_limit));
        }
        const MonitorOutputs outputs = slot.monitor->process(batch);
        publish(outputs);
        auto status = slot.monitor->status();
        const auto totals = slot.monitor->totals();

        lock.lock();
        slot.status = std::move(status);
        slot.totals = totals;
        if (!slot.inbox.empty() || slot.overflow > 0) {
            ready_.push_back(robot_id);
        } else {
            slot.scheduled = false;
        }
    }
}

void FloatService::Impl::publish(const MonitorOutputs& outputs) {
    for (const auto& index : outputs.indices) {
        if (auto written = index_writer_->write(index); !written) {
            spdlog::error("{}", written.error().message);
        }
    }
    for (std::size_t i = 0; i < outputs.alerts.size(); ++i) {
        const msg::FailureAlert& alert = outputs.alerts[i];
        if (auto written = alert_writer_->write(alert); !written) {
            spdlog::error("{}", written.error().message);
        }
        if (raised_alerts_) {
            std::lock_guard lock(mutex_);
            unjournalled_.emplace_back(alert, outputs.alert_stamps_ns[i]);
        }
    }
    if (raised_alerts_ && !outputs.alerts.empty()) {
        // Acknowledged after the writer's next heartbeat (50 ms, qos.xml); a
        // reader slower than this leaves it to the status tick.
        journal_acknowledged_alerts(std::chrono::milliseconds(200));
    }
}

// Journalled only once every reader has the alert: a kill before that (the
// sample still unsent or unrepaired) repeats it after a restart rather than
// losing it.
void FloatService::Impl::journal_acknowledged_alerts(std::chrono::milliseconds wait) {
    constexpr std::size_t pending_limit = 1024;
    std::lock_guard journalling(journal_mutex_);
    std::deque<std::pair<msg::FailureAlert, std::int64_t>> pending;
    {
        std::lock_guard lock(mutex_);
        pending.swap(unjournalled_);
    }
    if (pending.empty()) {
        return;
    }
    const auto report = [this](const std::string& why, std::size_t alerts) {
        unrecorded_alerts_ += alerts;
        spdlog::error("{} ({} alert(s) not journalled so far; a restart may raise them again)", why,
                      unrecorded_alerts_);
    };
    if (!alert_writer_->wait_for_acknowledgments(wait)) {
        std::lock_guard lock(mutex_);
        unjournalled_.insert(unjournalled_.begin(), pending.begin(), pending.end());  // next time
        if (unjournalled_.size() > pending_limit) {
            const std::size_t dropped = unjournalled_.size() - pending_limit;
            unjournalled_.erase(unjournalled_.begin(), unjournalled_.begin() + static_cast<std::ptrdiff_t>(dropped));
            report("alerts no reader acknowledged", dropped);
        }
        return;
    }
    for (const auto& [alert, stamp] : pending) {
        if (auto recorded = raised_alerts_->record(alert, stamp); !recorded) {
            report(recorded.error().message, 1);
        }
    }
    if (const auto error = raised_alerts_->compaction_error(); !error.empty()) {
        spdlog::warn("alert journal: {} (appending goes on)", error);
    }
}

void FloatService::Impl::publish_threshold(const fc::CalibrationKey& key, const fc::Calibration& calibration) {
    msg::ThresholdState state;
    state.task(key.task);
    state.policy_version(key.policy_version);
    state.detector(key.detector);
    state.delta(calibration.delta());
    state.has_threshold(calibration.threshold().has_value());
    state.threshold(calibration.threshold().value_or(0.0));
    state.calibration_count(static_cast<std::uint32_t>(calibration.successes().size()));
    state.inherited_from(calibration.inherited_from());
    state.stamp_ns(now_ns());
    if (auto written = threshold_writer_->write(state); !written) {
        spdlog::error("{}", written.error().message);
    }
}

void FloatService::Impl::service_problem(const std::string& message) {
    spdlog::error("{}", message);
    {
        std::lock_guard lock(mutex_);
        library_problem_ = message;
        degraded_ = true;
    }
    publish_heartbeat(msg::SERVICE_DEGRADED);
}

void FloatService::Impl::publish_heartbeat(msg::ServiceState state) {
    std::string message;
    {
        std::lock_guard lock(mutex_);
        const std::string save_error = calibrations_ ? calibrations_->save_error() : "";
        if (state == msg::SERVICE_RUNNING && (degraded_ || !save_error.empty())) {
            state = msg::SERVICE_DEGRADED;
        }
        std::vector<std::string> notes;
        for (const auto& note : {save_error, library_problem_, unknown_robots_note_, undecodable_note_}) {
            if (!note.empty()) {
                notes.push_back(note);
            }
        }
        message = fmt::format("{}", fmt::join(notes, "; "));
    }
    if (auto written = service_status_->publish(state, message); !written) {
        spdlog::error("{}", written.error().message);
    }
}

void FloatService::Impl::heartbeat_loop(std::size_t watched) {
    std::unique_lock lock(mutex_);
    while (!stopping_) {
        loops_.beat(watched);
        heartbeat_wakeup_.wait_for(lock, heartbeat_period, [this] { return stopping_; });
        std::vector<msg::DetectorStatus> statuses;
        for (const auto& [robot_id, slot] : robots_) {
            statuses.insert(statuses.end(), slot.status.begin(), slot.status.end());
        }
        const std::uint64_t refused = embedding_reader_ ? embedding_reader_->refused_samples() : 0;
        if (refused > undecodable_samples_) {
            undecodable_samples_ = refused;
            undecodable_note_ = fmt::format("{} undecodable or oversized embedding sample(s) refused", refused);
        }
        lock.unlock();
        for (const auto& status : statuses) {
            if (auto written = status_writer_->write(status); !written) {
                spdlog::error("{}", written.error().message);
            }
        }
        publish_heartbeat(msg::SERVICE_RUNNING);
        if (raised_alerts_) {
            journal_acknowledged_alerts(std::chrono::milliseconds(200));
        }
        expire_parked_events(now_ns());
        lock.lock();
    }
}

void FloatService::Impl::stop() {
    // No more input, then finish what was received, then a last status.
    embedding_reader_.reset();
    event_reader_.reset();
    assignment_reader_.reset();
    expire_parked_events(std::numeric_limits<std::int64_t>::max());  // no session will come for them now
    {
        std::lock_guard lock(mutex_);
        if (stopping_) {
            return;
        }
        stopping_ = true;
    }
    work_ready_.notify_all();
    heartbeat_wakeup_.notify_all();
    for (auto& worker : workers_) {
        worker.join();
    }
    workers_.clear();
    if (heartbeat_.joinable()) {
        heartbeat_.join();
    }
    if (service_status_) {
        std::vector<msg::DetectorStatus> statuses;
        for (const auto& [robot_id, slot] : robots_) {
            statuses.insert(statuses.end(), slot.status.begin(), slot.status.end());
        }
        for (const auto& status : statuses) {
            (void)status_writer_->write(status);
        }
        publish_heartbeat(msg::SERVICE_STOPPING);
        // Let reliable readers have the last samples before the writers go.
        (void)index_writer_->wait_for_acknowledgments(std::chrono::seconds(2));
        (void)alert_writer_->wait_for_acknowledgments(std::chrono::seconds(2));
        if (raised_alerts_) {
            journal_acknowledged_alerts(std::chrono::milliseconds(0));
        }
        service_status_->flush();
    }
}

ServiceSummary FloatService::Impl::summary() const {
    ServiceSummary s;
    std::lock_guard lock(mutex_);
    s.robots = robots_.size();
    for (const auto& [robot_id, slot] : robots_) {
        s.evaluations += slot.totals.evaluations;
        s.skipped_evaluations += slot.totals.skipped;
        s.alerts += slot.totals.alerts;
        s.input_problems += slot.totals.problems;
    }
    s.refused_samples = unknown_robot_samples_ + undecodable_samples_;
    {
        std::lock_guard sessions_lock(sessions_mutex_);
        s.refused_verdicts = refused_verdicts_;
    }
    s.calibrations = calibrations_ ? calibrations_->snapshot().size() : 0;
    return s;
}

Result<std::unique_ptr<FloatService>> FloatService::start(const config::FloatServiceConfig& config) {
    auto impl = std::make_unique<Impl>(config);
    if (auto started = impl->start(); !started) {
        impl->stop();
        return started.error();
    }
    return std::unique_ptr<FloatService>(new FloatService(std::move(impl)));
}

FloatService::FloatService(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

FloatService::~FloatService() {
    stop();
}

void FloatService::stop() {
    impl_->stop();
}

ServiceSummary FloatService::summary() const {
    return impl_->summary();
}
const LoopWatch& FloatService::loops() const {
    return impl_->loops();
}

}  // namespace armada::float_service
