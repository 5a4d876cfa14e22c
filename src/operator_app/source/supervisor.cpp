#include "armada/operator_app/supervisor.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <map>
#include <mutex>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/dds/participant.hpp"
#include "armada/messages/episodes.hpp"
#include "armada/sim/episodes.hpp"
#include "armada/sim_bridge/sim_state.hpp"

namespace armada::operator_app {

namespace fdds = eprosima::fastdds::dds;

class Supervisor::Impl {
public:
    explicit Impl(SupervisorOptions options) : options_(std::move(options)) {}

    Result<void> start() {
        auto participant = dds::Participant::create({.domain_id = options_.dds.domain_id,
                                                     .profile = options_.dds.profile,
                                                     .name = "armada supervisor " + options_.supervisor_id,
                                                     .writes_in = dds::operator_partition(options_.supervisor_id)});
        if (!participant) return participant.error();
        participant_ = std::move(participant).value();
        auto alerts = participant_->create_writer<msg::FailureAlert>();
        if (!alerts) return alerts.error();
        alert_writer_.emplace(std::move(alerts).value());
        dds::ReaderOptions<msg::RobotState> states;
        states.on_sample = [this](const msg::RobotState& s, const fdds::SampleInfo& info) {
            if (!info.valid_data) return;
            std::lock_guard lock(mutex_);
            watched_[s.robot_id().to_string()].state = s;
        };
        dds::ReaderOptions<msg::SimState> scenes;
        scenes.on_sample = [this](const msg::SimState& s, const fdds::SampleInfo& info) {
            if (!info.valid_data) return;
            std::lock_guard lock(mutex_);
            if (!sim_bridge::scene_is_complete(s)) {
                if (counters_.malformed_scenes++ == 0) {
                    spdlog::warn(
                        "supervisor: robot '{}': a sim_state sample with {} objects or non-finite values; "
                        "ignored (further ones are counted)",
                        s.robot_id().to_string(), s.object_count());
                }
                return;
            }
            watch(s);
        };
        auto a = participant_->create_reader<msg::RobotState>(std::move(states));
        auto b = participant_->create_reader<msg::SimState>(std::move(scenes));
        if (!a) return a.error();
        if (!b) return b.error();
        state_reader_.emplace(std::move(a).value());
        scene_reader_.emplace(std::move(b).value());
        return success();
    }

    void run(const std::function<bool()>& stop) {
        while (!stop()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }

    SupervisorCounters counters() const {
        std::lock_guard lock(mutex_);
        return counters_;
    }

    void shutdown() {
        scene_reader_.reset();
        state_reader_.reset();
    }

private:
    struct Watched {
        std::optional<msg::RobotState> state;
        msg::EpisodeRef episode;
        std::uint32_t segment = 0;
        bool alerted = false;         // in this segment
        double best_work = 1e9;       // the least remaining work seen in this segment
        std::uint32_t best_step = 0;  // and when
        std::optional<std::uint32_t> noticed_at;
        bool marked = false;
    };

    // One scene of one robot: does it look like the policy is failing?
    void watch(const msg::SimState& scene) {
        Watched& w = watched_[scene.robot_id().to_string()];
        if (!w.state || w.state->mode() != msg::MODE_POLICY ||
            !messages::same_episode(w.state->episode(), scene.episode())) {
            return;
        }
        if (!messages::same_episode(w.episode, scene.episode()) || w.segment != w.state->segment()) {
            w = Watched{w.state, scene.episode(), w.state->segment(), false, 1e9, scene.step(), std::nullopt, false};
        }
        if (w.alerted) return;
        const double work = sim::remaining_work(sim_bridge::scene_from(scene));
        if (work < w.best_work - 0.005) {
            w.best_work = work;
            w.best_step = scene.step();
        }
        if (!w.noticed_at) {
            if (scene.failure().to_string() != "none") {
                w.noticed_at = scene.step();
                w.marked = true;
            } else if (scene.step() >= w.best_step + static_cast<std::uint32_t>(options_.patience_steps)) {
                w.noticed_at = scene.step();
            }
        }
        if (w.noticed_at && scene.step() >= *w.noticed_at + static_cast<std::uint32_t>(options_.reaction_steps)) {
            raise(scene, w);
        }
    }

    void raise(const msg::SimState& scene, Watched& w) {
        msg::FailureAlert alert;
        alert.robot_id(scene.robot_id());
        alert.episode(scene.episode());
        alert.segment(w.segment);
        alert.step(scene.step());
        alert.detector("human");
        alert.rewind_step(scene.step());  // no rewind: take over from here
        alert.stamp_ns(now_ns());
        if (auto written = alert_writer_->write(alert); !written) {
            spdlog::error("supervisor: {}", written.error().message);
            return;
        }
        w.alerted = true;
        ++counters_.alerts;
        ++(w.marked ? counters_.failures_seen : counters_.stalls_seen);
        spdlog::info("supervisor: robot '{}' episode {} looks like failing at step {} ({}); asking for help",
                     scene.robot_id().to_string(), scene.episode().episode(), scene.step(),
                     w.marked ? scene.failure().to_string() : "no progress");
    }

    SupervisorOptions options_;
    std::shared_ptr<dds::Participant> participant_;
    std::optional<dds::Writer<msg::FailureAlert>> alert_writer_;
    std::optional<dds::Reader<msg::RobotState>> state_reader_;
    std::optional<dds::Reader<msg::SimState>> scene_reader_;
    mutable std::mutex mutex_;
    std::map<std::string, Watched> watched_;
    SupervisorCounters counters_;
};

Result<std::unique_ptr<Supervisor>> Supervisor::start(const SupervisorOptions& options) {
    if (options.reaction_steps < 0 || options.patience_steps < 1) {
        return Error{"supervisor: reaction steps must be >= 0 and patience steps >= 1"};
    }
    auto impl = std::make_unique<Impl>(options);
    if (auto started = impl->start(); !started) return started.error();
    return std::unique_ptr<Supervisor>(new Supervisor(std::move(impl)));
}

Supervisor::Supervisor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Supervisor::~Supervisor() {
    impl_->shutdown();
}
void Supervisor::run(const std::function<bool()>& stop) {
    impl_->run(stop);
}
SupervisorCounters Supervisor::counters() const {
    return impl_->counters();
}

}  // namespace armada::operator_app
