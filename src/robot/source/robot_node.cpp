#include "armada/robot/robot_node.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/common/first_error.hpp"
#include "armada/common/statistics.hpp"
#include "armada/dds/participant.hpp"
#include "armada/fleet/robot_queue_agent.hpp"
#include "armada/robot/external_backend.hpp"
#include "armada/robot/external_policy.hpp"
#include "armada/robot/factory.hpp"
#include "armada/robot/sim_backend.hpp"
#include "armada/sim_bridge/sim_state.hpp"

namespace armada::robot {

namespace fdds = eprosima::fastdds::dds;

namespace {

// No operator's identity may publish here: the teleop reader's partition between sessions.
const std::string no_operator_partition = dds::operator_partition("");

// state_dir, else systemd's StateDirectory (its first folder); empty: none.
std::string episode_counter_file(const config::RobotConfig& config) {
    std::string folder = config.state_dir;
    if (folder.empty()) {
        const char* state_directory = std::getenv("STATE_DIRECTORY");
        folder = state_directory == nullptr
                     ? ""
                     : std::string(state_directory).substr(0, std::string(state_directory).find(':'));
    }
    return folder.empty()
               ? ""
               : (std::filesystem::path(folder) / fmt::format("robot-{}.next_episode", config.robot_id)).string();
}

}  // namespace

class RobotNode::Impl {
public:
    explicit Impl(const config::RobotConfig& config) : config_(config) {}

    Result<void> start();
    RobotNodeSummary run(const std::function<bool()>& stop, const std::function<void()>& after_cycle);
    void wait_for_subscribers(const std::function<bool()>& stop);
    void shutdown();

private:
    using Input = std::function<void(Rollout&, std::int64_t now)>;

    void post(Input input) {
        std::lock_guard lock(inbox_mutex_);
        inbox_.push_back(std::move(input));
    }
    void drain_inbox(std::int64_t now);
    // Teleop is read from the partition of the operator of this robot's session only.
    void follow_commanding_operator();
    void publish(RolloutOutputs outputs);
    template <class T>
    void write(std::optional<dds::Writer<T>>& writer, const T& sample);

    config::RobotConfig config_;
    // The participant first: the backend and policy may hold readers and writers on it.
    std::shared_ptr<dds::Participant> participant_;
    std::unique_ptr<RobotBackend> backend_;
    std::unique_ptr<Policy> policy_;
    SimBackend* sim_ = nullptr;  // backend_, when it is the simulation
    std::unique_ptr<Rollout> rollout_;

    std::optional<dds::Writer<msg::Observation>> observation_writer_;
    std::optional<dds::Writer<msg::PolicyEmbedding>> embedding_writer_;
    std::optional<dds::Writer<msg::RobotState>> state_writer_;
    std::optional<dds::Writer<msg::EpisodeEvent>> event_writer_;
    std::optional<dds::Writer<msg::RewindReference>> reference_writer_;
    std::optional<dds::Writer<msg::SimState>> sim_state_writer_;
    std::optional<dds::Reader<msg::FailureAlert>> alert_reader_;
    std::optional<dds::Reader<msg::PolicyEmbedding>> embedding_reader_;  // embeddings: external
    std::optional<dds::Reader<msg::TeleopCommand>> teleop_reader_;
    std::string teleop_from_;  // the operator teleop_reader_ reads from, empty: none
    std::optional<dds::Reader<msg::EpisodeEvent>> event_reader_;
    std::unique_ptr<fleet::RobotQueueLink> queue_;

    std::mutex inbox_mutex_;
    std::vector<Input> inbox_;
    std::string last_write_error_;
};

Result<void> RobotNode::Impl::start() {
    const std::string& id = config_.robot_id;
    auto participant = dds::Participant::create({.domain_id = config_.common.dds.domain_id,
                                                 .profile = config_.common.dds.profile,
                                                 .name = "armada robot " + id,
                                                 .writes_in = dds::robot_partition(id),
                                                 .exclusive = true});
    if (!participant) {
        return participant.error();
    }
    participant_ = std::move(participant).value();
    auto parts = make_robot_parts(config_, participant_);
    if (!parts) {
        return parts.error();
    }
    backend_ = std::move(parts->backend);
    policy_ = std::move(parts->policy);
    sim_ = parts->sim;

    RolloutSettings settings;
    settings.robot_id = id;
    settings.task = config_.task;
    settings.policy_version = config_.policy_version;
    settings.backend = std::string(config::name_of(config::backends, config_.backend));
    settings.max_steps = config_.max_steps;
    settings.episodes = config_.episodes;
    settings.first_episode = config_.data_dir.empty() ? 0 : episode_store::next_episode_number(config_.data_dir, id);
    settings.counter_file = episode_counter_file(config_);
    if (!settings.counter_file.empty()) {
        std::error_code error;
        std::filesystem::create_directories(std::filesystem::path(settings.counter_file).parent_path(), error);
        if (error) {
            return config_error(fmt::format("state_dir: cannot create {}: {}",
                                            std::filesystem::path(settings.counter_file).parent_path().string(),
                                            error.message()));
        }

        auto counted = episode_store::read_episode_counter(settings.counter_file);
        if (counted) {
            settings.first_episode = std::max(settings.first_episode, counted.value());
        } else {
            spdlog::error("robot '{}': {}; numbering from the store ({}), the file is rewritten", id,
                          counted.error().message, settings.first_episode);
        }
    } else if (config_.data_dir.empty()) {
        spdlog::warn(
            "robot '{}': neither an episode store (data_dir) nor a state folder (state_dir, $STATE_DIRECTORY): "
            "episodes are numbered from 0 at every start",
            id);
    }
    settings.control_period_s = 1.0 / config_.control_rate_hz;
    settings.pause_between_episodes_s = config_.pause_between_episodes_s;
    settings.rewind_max_speed_mps = config_.rewind_max_speed_mps;
    settings.rewind_max_accel_mps2 = config_.rewind_max_accel_mps2;
    settings.teleop_max_speed_mps = config_.teleop_max_speed_mps;
    settings.teleop_deadline_ns = static_cast<std::int64_t>(config_.teleop_deadline_ms * 1e6);
    settings.reassign_after_ns = static_cast<std::int64_t>(config_.teleop_reassign_after_s * 1e9);
    settings.workspace_min = Vec3(config_.workspace.min[0], config_.workspace.min[1], config_.workspace.min[2]);
    settings.workspace_max = Vec3(config_.workspace.max[0], config_.workspace.max[1], config_.workspace.max[2]);
    settings.publish_embeddings = config_.embeddings == config::EmbeddingSource::node;
    settings.jpeg_quality = config_.jpeg_quality;
    settings.data_dir = config_.data_dir;
    settings.request_prefix = fmt::format("{}-{:x}", id, now_ns() / 1'000'000);
    rollout_ = std::make_unique<Rollout>(settings, *backend_, *policy_);

    auto observations = participant_->create_writer<msg::Observation>();
    auto embeddings = participant_->create_writer<msg::PolicyEmbedding>();
    auto states = participant_->create_writer<msg::RobotState>();
    auto events = participant_->create_writer<msg::EpisodeEvent>();
    auto references = participant_->create_writer<msg::RewindReference>();
    auto sim_states = participant_->create_writer<msg::SimState>();
    if (auto created = first_error(observations, embeddings, states, events, references, sim_states); !created) {
        return created;
    }
    observation_writer_.emplace(std::move(observations).value());
    if (settings.publish_embeddings) {
        embedding_writer_.emplace(std::move(embeddings).value());
    }
    state_writer_.emplace(std::move(states).value());
    event_writer_.emplace(std::move(events).value());
    reference_writer_.emplace(std::move(references).value());
    if (sim_) {
        sim_state_writer_.emplace(std::move(sim_states).value());
    }

    dds::ReaderOptions<msg::FailureAlert> alert_options;
    alert_options.on_sample = [this, id](const msg::FailureAlert& a, const fdds::SampleInfo& info) {
        if (info.valid_data && a.robot_id() == id) {
            // Stamped on arrival: the alert's latency as the robot saw it.
            post([a, arrived = now_ns()](Rollout& r, std::int64_t) { r.on_alert(a, arrived); });
        }
    };
    dds::ReaderOptions<msg::TeleopCommand> teleop_options;
    teleop_options.partitions = {no_operator_partition};
    teleop_options.on_sample = [this, id](const msg::TeleopCommand& c, const fdds::SampleInfo& info) {
        if (info.valid_data && c.robot_id() == id) {
            // Judged against the arrival time, not the time the loop gets to it.
            post([c, arrived = now_ns()](Rollout& r, std::int64_t) { r.on_teleop(c, arrived); });
        }
    };
    dds::ReaderOptions<msg::EpisodeEvent> event_options;
    event_options.on_sample = [this, id](const msg::EpisodeEvent& e, const fdds::SampleInfo& info) {
        if (info.valid_data && e.robot_id() == id && e.source_id() != id) {
            post([e](Rollout& r, std::int64_t now) { r.on_operator_event(e, now); });
        }
    };
    // A policy process embeds this robot's steps: the store keeps what it published.
    if (!settings.publish_embeddings) {
        dds::ReaderOptions<msg::PolicyEmbedding> embedding_options;
        // Live samples only: a restarted node has no use for the history the policy process keeps.
        embedding_options.adjust_qos = [](fdds::DataReaderQos& qos) {
            qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
        };
        embedding_options.on_sample = [this, id](const msg::PolicyEmbedding& e, const fdds::SampleInfo& info) {
            if (info.valid_data && e.robot_id() == id) {
                post([e](Rollout& r, std::int64_t) { r.on_embedding(e); });
            }
        };
        auto embeddings_in = participant_->create_reader<msg::PolicyEmbedding>(std::move(embedding_options));
        if (!embeddings_in) {
            return embeddings_in.error();
        }
        embedding_reader_.emplace(std::move(embeddings_in).value());
    }
    auto alerts = participant_->create_reader<msg::FailureAlert>(std::move(alert_options));
    auto teleop = participant_->create_reader<msg::TeleopCommand>(std::move(teleop_options));
    auto operator_events = participant_->create_reader<msg::EpisodeEvent>(std::move(event_options));
    if (auto created = first_error(alerts, teleop, operator_events); !created) {
        return created;
    }
    alert_reader_.emplace(std::move(alerts).value());
    teleop_reader_.emplace(std::move(teleop).value());
    event_reader_.emplace(std::move(operator_events).value());

    fleet::RobotQueueLinkOptions queue_options;
    queue_options.robot_id = id;
    queue_options.on_assignment = [this](const msg::Assignment& a) {
        post([a](Rollout& r, std::int64_t now) { r.on_assignment(a, now); });
    };
    queue_options.on_operator_status = [this](const msg::OperatorStatus& s) {
        post([s](Rollout& r, std::int64_t now) { r.on_operator_status(s, now); });
    };
    auto queue = fleet::RobotQueueLink::start(participant_, std::move(queue_options));
    if (!queue) {
        return queue.error();
    }
    queue_ = std::move(queue).value();
    return success();
}

void RobotNode::Impl::follow_commanding_operator() {
    const std::string commanding = rollout_->session().commanding_operator();
    if (commanding == teleop_from_) {
        return;
    }
    teleop_from_ = commanding;
    const std::string partition = commanding.empty() ? no_operator_partition : dds::operator_partition(commanding);
    if (auto moved = teleop_reader_->set_partitions({partition}); !moved) {
        spdlog::error("robot '{}': {}", config_.robot_id, moved.error().message);
    }
}

void RobotNode::Impl::drain_inbox(std::int64_t now) {
    std::vector<Input> inputs;
    {
        std::lock_guard lock(inbox_mutex_);
        inputs.swap(inbox_);
    }
    for (auto& input : inputs) {
        input(*rollout_, now);
    }
}

template <class T>
void RobotNode::Impl::write(std::optional<dds::Writer<T>>& writer, const T& sample) {
    if (!writer) {
        return;
    }
    if (auto written = writer->write(sample); !written && written.error().message != last_write_error_) {
        last_write_error_ = written.error().message;
        spdlog::error("robot '{}': {}", config_.robot_id, last_write_error_);
    }
}

void RobotNode::Impl::publish(RolloutOutputs outputs) {
    if (outputs.reference) write(reference_writer_, *outputs.reference);
    if (outputs.embedding) write(embedding_writer_, *outputs.embedding);
    for (const auto& event : outputs.events) {
        write(event_writer_, event);
    }
    if (outputs.observation) write(observation_writer_, *outputs.observation);
    if (outputs.state) write(state_writer_, *outputs.state);
    if (sim_ && outputs.state) {
        msg::SimState s = sim_bridge::describe_scene(sim_->world().state());
        s.robot_id(config_.robot_id);
        s.episode(outputs.state->episode());
        s.task_done(sim_->world().success());
        if (const auto alone = rollout_->alert_counterfactual()) {
            s.counterfactual_known(true);
            s.policy_would_succeed(*alone);
        }
        s.stamp_ns(outputs.state->stamp_ns());
        write(sim_state_writer_, s);
    }
    if (!outputs.queue.empty()) {
        if (auto written = queue_->write(outputs.queue); !written) {
            spdlog::error("robot '{}': intervention queue: {}", config_.robot_id, written.error().message);
        }
    }
}

void RobotNode::Impl::wait_for_subscribers(const std::function<bool()>& stop) {
    const int observers = config_.start_wait_for_observers;
    const bool detector = config_.start_wait_for_detector && embedding_writer_;
    if (observers == 0 && !detector) {
        return;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(config_.start_timeout_s);
    const auto slice = std::chrono::milliseconds(100);
    while (!stop()) {
        const bool seen = observation_writer_->wait_for_matched(observers, slice) &&
                          (!detector || embedding_writer_->wait_for_matched(1, slice));
        if (seen) {
            return;
        }
        if (std::chrono::steady_clock::now() >= deadline) {
            spdlog::warn("robot '{}': starting without the subscribers start: asks for ({} observer(s){}) after {} s",
                         config_.robot_id, observers, detector ? ", a FLOAT service" : "", config_.start_timeout_s);
            return;
        }
    }
}

RobotNodeSummary RobotNode::Impl::run(const std::function<bool()>& stop, const std::function<void()>& after_cycle) {
    using clock = std::chrono::steady_clock;
    const auto period =
        std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(1.0 / config_.control_rate_hz));
    RobotNodeSummary summary;
    wait_for_subscribers(stop);
    std::vector<double> cycle_ms;
    auto next = clock::now();
    while (!stop() && rollout_->mode() != Mode::finished) {
        const auto began = clock::now();
        const std::int64_t now = now_ns();
        drain_inbox(now);
        rollout_->tick(now);
        publish(rollout_->take_outputs());
        follow_commanding_operator();
        if (const auto conflict = participant_->identity_conflict(); conflict && conflict->other_is_older) {
            summary.duplicate_of = conflict->other_name;
            break;
        }
        const auto ended = clock::now();
        cycle_ms.push_back(std::chrono::duration<double, std::milli>(ended - began).count());
        after_cycle();
        next += period;
        if (ended > next) {
            ++summary.overruns;
            next = ended;  // late: start the next period now, do not try to catch up
        }
        std::this_thread::sleep_until(next);
    }
    // A simulated reviewer's verdict on the last episode is on its way: the store keeps it.
    const auto review_deadline = clock::now() + std::chrono::duration<double>(config_.review_wait_s);
    while (!stop() && rollout_->awaiting_review() && clock::now() < review_deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        drain_inbox(now_ns());
        after_cycle();  // the watchdog
    }
    const std::int64_t now = now_ns();
    drain_inbox(now);
    rollout_->stop(now);
    publish(rollout_->take_outputs());
    summary.counters = rollout_->counters();
    summary.backend = {{"kind", config::name_of(config::backends, config_.backend)}, {"name", backend_->name()}};
    if (const auto* external = dynamic_cast<const ExternalBackend*>(backend_.get())) {
        const auto c = external->counters();
        summary.backend.update({{"states", c.states},
                                {"frames", c.frames},
                                {"rejected", c.rejected},
                                {"commands", c.commands},
                                {"silent_periods", c.silent_periods}});
    }
    summary.policy = {{"kind", config::name_of(config::policy_kinds, config_.policy.kind)}};
    if (const auto* external = dynamic_cast<const ExternalPolicy*>(policy_.get())) {
        const auto c = external->counters();
        summary.policy.update({{"actions", c.actions},
                               {"executed", c.executed},
                               {"rejected", c.rejected},
                               {"missed_deadlines", c.missed_deadlines}});
    }
    if (!cycle_ms.empty()) {
        summary.cycle_p50_ms = percentile(cycle_ms, 50);
        summary.cycle_p99_ms = percentile(cycle_ms, 99);
    }
    return summary;
}

void RobotNode::Impl::shutdown() {
    alert_reader_.reset();
    embedding_reader_.reset();
    teleop_reader_.reset();
    event_reader_.reset();
    queue_.reset();
    // Episode ends and verdicts must reach the FLOAT service before the participant goes.
    if (event_writer_) {
        (void)event_writer_->wait_for_acknowledgments(std::chrono::seconds(2));
    }
    if (embedding_writer_) {
        (void)embedding_writer_->wait_for_acknowledgments(std::chrono::seconds(2));
    }
}

Result<std::unique_ptr<RobotNode>> RobotNode::create(const config::RobotConfig& config) {
    auto impl = std::make_unique<Impl>(config);
    if (auto started = impl->start(); !started) {
        impl->shutdown();
        return started.error();
    }
    return std::unique_ptr<RobotNode>(new RobotNode(std::move(impl)));
}

RobotNode::RobotNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotNode::~RobotNode() {
    impl_->shutdown();
}

RobotNodeSummary RobotNode::run(const std::function<bool()>& stop, const std::function<void()>& after_cycle) {
    return impl_->run(stop, after_cycle);
}

}  // namespace armada::robot
