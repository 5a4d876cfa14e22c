#include "armada/operator_app/simulated_operator.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <map>
#include <mutex>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/common/first_error.hpp"
#include "armada/dds/participant.hpp"
#include "armada/dds/profiles.hpp"
#include "armada/fleet/operator_agent.hpp"
#include "armada/fleet/operator_session.hpp"
#include "armada/messages/episodes.hpp"
#include "armada/operator_app/judgement.hpp"
#include "armada/operator_app/recovery.hpp"
#include "armada/operator_app/teleop_command.hpp"
#include "armada/sim_bridge/sim_state.hpp"

namespace armada::operator_app {

namespace fdds = eprosima::fastdds::dds;

namespace {

using Vec3 = Eigen::Vector3d;

}  // namespace

class SimulatedOperator::Impl {
public:
    explicit Impl(const config::OperatorConfig& config)
        : config_(config),
          judgement_(config.judgement_error, config.judgement_seed),
          session_(
              config.operator_id, config.tasks, now_ns(),
              fleet::OperatorSession::offer_lapse_for(dds::participant_lease_or_default(config.common.dds.profile))) {}

    Result<void> start();
    void run(const std::function<bool()>& stop);
    SimulatedOperatorCounters counters() const {
        std::lock_guard lock(mutex_);
        return counters_;
    }
    std::string duplicate_of() const {
        std::lock_guard lock(mutex_);
        return duplicate_of_;
    }
    void shutdown() {
        state_reader_.reset();
        sim_reader_.reset();
        if (link_) {
            (void)link_->write(session_.offline(now_ns()));  // leaving on purpose: offline at once
        }
        link_.reset();
    }

private:
    using Input = std::function<void(fleet::OperatorSession&, std::int64_t now)>;

    // What this operator does in the session being served (control thread only).
    struct Work {
        std::int64_t started_ns = 0;
        Vec3 takeover_pose = Vec3::Zero();
        std::uint32_t takeover_step = 0;
        std::int64_t teleop_started_ns = 0;
        std::optional<std::int64_t> holding_since_ns;
        int zero_commands_due = 0;  // re-anchoring after a hold: zero targets first
        std::uint64_t seq = 0;
    };

    void post(Input input) {
        std::lock_guard lock(mutex_);
        inbox_.push_back(std::move(input));
    }
    // Writes what the session produced and follows its sessions starting and ending.
    void flush(std::int64_t now);
    void work_hold(std::int64_t now);
    void work_teleop(const msg::Assignment& session, std::int64_t now);
    void take_over(const msg::RobotState& state, std::int64_t now);
    void send_command(const msg::Assignment& session, const msg::SimState& sim);
    void send_target(const msg::Assignment& session, const Vec3& displacement, double gripper);
    void end(Result<void> result, std::uint64_t SimulatedOperatorCounters::*counter, std::int64_t now);
    bool false_alarm(const msg::Assignment& session, const std::optional<msg::SimState>& sim, std::int64_t now);

    config::OperatorConfig config_;
    std::unique_ptr<fleet::OperatorLink> link_;
    std::string duplicate_of_;
    std::optional<dds::Writer<msg::TeleopCommand>> command_writer_;
    std::optional<dds::Reader<msg::RobotState>> state_reader_;
    std::optional<dds::Reader<msg::SimState>> sim_reader_;
    sim::ScriptedExpert recovery_;
    Judgement judgement_;             // control thread only
    fleet::OperatorSession session_;  // control thread only
    std::optional<Work> work_;        // control thread only

    mutable std::mutex mutex_;
    std::vector<Input> inbox_;
    std::map<std::string, msg::RobotState> robot_states_;
    std::map<std::string, msg::SimState> sim_states_;
    std::uint64_t malformed_scenes_ = 0;
    SimulatedOperatorCounters counters_;
};

Result<void> SimulatedOperator::Impl::start() {
    fleet::OperatorLinkOptions options;
    options.operator_id = config_.operator_id;
    options.domain_id = config_.common.dds.domain_id;
    options.profile = config_.common.dds.profile;
    options.on_assignment = [this](const msg::Assignment& a) {
        post([a](fleet::OperatorSession& s, std::int64_t now) { s.on_assignment(a, now); });
    };
    options.on_request = [this](const msg::InterventionRequest& r) {
        post([r](fleet::OperatorSession& s, std::int64_t) { s.on_request(r); });
    };
    auto link = fleet::OperatorLink::start(options);
    if (!link) {
        return link.error();
    }
    link_ = std::move(link).value();
    const auto participant = link_->participant();
    auto commands = participant->create_writer<msg::TeleopCommand>();
    if (!commands) {
        return commands.error();
    }
    command_writer_.emplace(std::move(commands).value());
    dds::ReaderOptions<msg::RobotState> state_options;
    state_options.on_sample = [this](const msg::RobotState& s, const fdds::SampleInfo& info) {
        if (info.valid_data) {
            std::lock_guard lock(mutex_);
            robot_states_[s.robot_id().to_string()] = s;
        }
    };
    dds::ReaderOptions<msg::SimState> sim_options;
    sim_options.on_sample = [this](const msg::SimState& s, const fdds::SampleInfo& info) {
        if (!info.valid_data) return;
        std::lock_guard lock(mutex_);
        if (!sim_bridge::scene_is_complete(s)) {
            if (malformed_scenes_++ == 0) {
                spdlog::warn(
                    "operator '{}': robot '{}': a sim_state sample with {} objects or non-finite values; "
                    "ignored (further ones are not logged)",
                    config_.operator_id, s.robot_id().to_string(), s.object_count());
            }
            return;
        }
        sim_states_[s.robot_id().to_string()] = s;
    };
    auto states = participant->create_reader<msg::RobotState>(std::move(state_options));
    auto sims = participant->create_reader<msg::SimState>(std::move(sim_options));
    if (auto created = first_error(states, sims); !created) {
        return created;
    }
    state_reader_.emplace(std::move(states).value());
    sim_reader_.emplace(std::move(sims).value());
    flush(now_ns());  // the first status: idle
    return success();
}

void SimulatedOperator::Impl::flush(std::int64_t now) {
    if (auto written = link_->write(session_.take_outputs()); !written) {
        spdlog::error("operator '{}': {}", config_.operator_id, written.error().message);
    }
    for (const auto& e : session_.take_events()) {
        if (e.kind == fleet::OperatorSessionEvent::Kind::started) {
            work_ = Work{};
            work_->started_ns = now;
            std::lock_guard lock(mutex_);
            ++counters_.sessions;
        } else {
            work_.reset();
        }
    }
}

void SimulatedOperator::Impl::end(Result<void> result, std::uint64_t SimulatedOperatorCounters::*counter,
                                  std::int64_t now) {
    if (!result) {
        spdlog::warn("{}", result.error().message);
        return;
    }
    {
        std::lock_guard lock(mutex_);
        ++(counters_.*counter);
    }
    flush(now);
}

void SimulatedOperator::Impl::run(const std::function<bool()>& stop) {
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / config_.command_rate_hz));
    auto next = std::chrono::steady_clock::now();
    while (!stop()) {
        if (const auto conflict = link_->participant()->identity_conflict(); conflict && conflict->other_is_older) {
            std::lock_guard lock(mutex_);
            duplicate_of_ = conflict->other_name;
            return;
        }
        next += period;
        std::this_thread::sleep_until(next);
        next = std::max(next, std::chrono::steady_clock::now());
        const std::int64_t now = now_ns();
        std::vector<Input> inputs;
        {
            std::lock_guard lock(mutex_);
            inputs.swap(inbox_);
        }
        for (auto& input : inputs) {
            input(session_, now);
        }
        session_.tick(now);
        flush(now);
        const auto session = session_.session();
        if (!session || !work_) {
            continue;
        }
        if (config_.simulated_behaviour == config::SimulatedBehaviour::hold) {
            work_hold(now);
        } else {
            work_teleop(*session, now);
        }
    }
}

namespace {

msg::Verdict release_verdict(config::ReleaseVerdict verdict) {
    switch (verdict) {
        case config::ReleaseVerdict::success: return msg::VERDICT_SUCCESS;
        case config::ReleaseVerdict::failure: return msg::VERDICT_FAILURE;
        case config::ReleaseVerdict::false_alarm: return msg::VERDICT_FALSE_ALARM;
        case config::ReleaseVerdict::discarded: return msg::VERDICT_DISCARDED;
    }
    return msg::VERDICT_SUCCESS;
}

}  // namespace

// Queue tests without robot nodes: the work takes hold_time_s.
void SimulatedOperator::Impl::work_hold(std::int64_t now) {
    if (static_cast<double>(now - work_->started_ns) / 1e9 < config_.hold_time_s) {
        return;
    }
    end(session_.release(release_verdict(config_.verdict), now), &SimulatedOperatorCounters::accepted, now);
}

void SimulatedOperator::Impl::take_over(const msg::RobotState& state, std::int64_t now) {
    const auto& p = state.ee_pose().position();
    work_->takeover_pose = Vec3(p[0], p[1], p[2]);
    work_->takeover_step = state.step();
    if (auto taken = session_.take_over(now); !taken) {
        spdlog::warn("{}", taken.error().message);
        return;
    }
    flush(now);
    {
        std::lock_guard lock(mutex_);
        ++counters_.takeovers;
    }
    work_->teleop_started_ns = now;
    spdlog::info("operator '{}': took over robot '{}' at step {}", config_.operator_id, state.robot_id().to_string(),
                 work_->takeover_step);
}

void SimulatedOperator::Impl::work_teleop(const msg::Assignment& session, std::int64_t now) {
    const std::string robot = session.robot_id().to_string();
    std::optional<msg::RobotState> state;
    std::optional<msg::SimState> sim;
    {
        std::lock_guard lock(mutex_);
        if (auto found = robot_states_.find(robot); found != robot_states_.end()) state = found->second;
        if (auto found = sim_states_.find(robot); found != sim_states_.end()) sim = found->second;
    }
    if (!state) {
        return;
    }
    if (!session_.taken_over()) {
        // The robot has put the scene back (the simulation restored it): take over from here.
        if (state->mode() == msg::MODE_SCENE_RESET && state->operator_id() == config_.operator_id &&
            !false_alarm(session, sim, now)) {
            take_over(*state, now);
        }
        return;
    }
    if (!sim) {
        return;
    }
    Work& work = *work_;
    const double elapsed = static_cast<double>(now - work.teleop_started_ns) / 1e9;
    // Commands go out at command_rate_hz, so a robot holding for long holds for
    // another reason: its episode reached the step cap.
    if (state->mode() != msg::MODE_HOLDING) {
        work.holding_since_ns.reset();
    } else if (!work.holding_since_ns) {
        work.holding_since_ns = now;
    }
    constexpr std::int64_t hold_before_giving_up_ns = 2'000'000'000;
    const bool stuck = work.holding_since_ns && now - *work.holding_since_ns > hold_before_giving_up_ns;
    if (sim->task_done()) {
        spdlog::info("operator '{}': robot '{}' finished the task under teleoperation; accepted", config_.operator_id,
                     robot);
        end(session_.release(msg::VERDICT_SUCCESS, now), &SimulatedOperatorCounters::accepted, now);
    } else if (config_.hand_back_after_steps > 0 &&
               state->step() >= work.takeover_step + static_cast<std::uint32_t>(config_.hand_back_after_steps)) {
        spdlog::info("operator '{}': handing robot '{}' back to the policy at step {}", config_.operator_id, robot,
                     state->step());
        end(session_.hand_back(now), &SimulatedOperatorCounters::handed_back, now);
    } else if (elapsed > config_.teleop_timeout_s || stuck) {
        spdlog::warn("operator '{}': robot '{}' not done after {:.0f} s of teleoperation{}; failure",
                     config_.operator_id, robot, elapsed, stuck ? " (it holds: the step cap)" : "");
        end(session_.release(msg::VERDICT_FAILURE, now), &SimulatedOperatorCounters::gave_up, now);
    } else if (state->mode() == msg::MODE_TELEOP || state->mode() == msg::MODE_HOLDING) {
        // A robot that held (commands late, or the link down) re-anchors on the
        // first command it gets again, taking it as "no displacement". So from
        // its pose the operator sends zero first and keeps its targets true.
        constexpr std::int64_t stale_after_ns = 500'000'000;
        const bool stale = now - state->stamp_ns() > stale_after_ns;
        if (stale || state->mode() == msg::MODE_HOLDING) {
            const auto& p = state->ee_pose().position();
            work.takeover_pose = Vec3(p[0], p[1], p[2]);
            work.zero_commands_due = 3;
        }
        if (stale) {
            return;  // nothing gets through until the robot's states are fresh again
        }
        if (work.zero_commands_due > 0) {
            --work.zero_commands_due;
            send_target(session, Vec3::Zero(), sim->gripper());
        } else {
            send_command(session, *sim);
        }
    }
}

// A person looks at the robot before taking over: was it really failing? The
// simulation's counterfactual at the alert says, through this operator's judgement.
bool SimulatedOperator::Impl::false_alarm(const msg::Assignment& session, const std::optional<msg::SimState>& sim,
                                          std::int64_t now) {
    if (!sim || !sim->counterfactual_known() || !messages::same_episode(sim->episode(), session.episode()) ||
        judgement_.robot_was_failing(sim->policy_would_succeed())) {
        return false;
    }
    spdlog::info("operator '{}': robot '{}' was not failing at its alert; false alarm, the policy continues",
                 config_.operator_id, session.robot_id().to_string());
    end(session_.release(msg::VERDICT_FALSE_ALARM, now), &SimulatedOperatorCounters::false_alarms, now);
    return true;
}

void SimulatedOperator::Impl::send_target(const msg::Assignment& session, const Vec3& displacement, double gripper) {
    const msg::TeleopCommand c =
        teleop_command(session, config_.operator_id, ++work_->seq, displacement, gripper, true);
    if (auto written = command_writer_->write(c); !written) {
        spdlog::error("{}", written.error().message);
        return;
    }
    std::lock_guard lock(mutex_);
    ++counters_.commands;
}

void SimulatedOperator::Impl::send_command(const msg::Assignment& session, const msg::SimState& sim) {
    const RecoveryTarget target = recovery_target(recovery_, sim, work_->takeover_pose);
    send_target(session, target.displacement, target.gripper);
}

Result<std::unique_ptr<SimulatedOperator>> SimulatedOperator::start(const config::OperatorConfig& config) {
    auto impl = std::make_unique<Impl>(config);
    if (auto started = impl->start(); !started) {
        impl->shutdown();
        return started.error();
    }
    return std::unique_ptr<SimulatedOperator>(new SimulatedOperator(std::move(impl)));
}

SimulatedOperator::SimulatedOperator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SimulatedOperator::~SimulatedOperator() {
    impl_->shutdown();
}
void SimulatedOperator::run(const std::function<bool()>& stop) {
    impl_->run(stop);
}
SimulatedOperatorCounters SimulatedOperator::counters() const {
    return impl_->counters();
}

std::string SimulatedOperator::duplicate_of() const {
    return impl_->duplicate_of();
}

}  // namespace armada::operator_app
