#include "armada/operator/simulated_operator.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <map>
#include <mutex>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/dds/episodes.hpp"
#include "armada/dds/participant.hpp"
#include "armada/fleet/operator_agent.hpp"
#include "armada/operator/judgement.hpp"
#include "armada/operator/recovery.hpp"
#include "armada/operator/teleop_device.hpp"
#include "armada/robot/sim_backend.hpp"

namespace armada::operator_app {

namespace fdds = eprosima::fastdds::dds;

namespace {

using Vec3 = Eigen::Vector3d;

}  // namespace

class SimulatedOperator::Impl {
public:
    explicit Impl(const config::OperatorConfig& config)
        : config_(config), judgement_(config.judgement_error, config.judgement_seed) {}

    Result<void> start();
    void run(const std::function<bool()>& stop);
    SimulatedOperatorCounters counters() const {
        std::lock_guard lock(mutex_);
        return counters_;
    }
    void shutdown() {
        agent_.reset();
        state_reader_.reset();
        sim_reader_.reset();
    }

private:
    enum class Phase { none, awaiting_reset, teleop, finished };

    void work_hold(const msg::Assignment& session, const std::function<bool()>& stop);
    void work_teleop(const msg::Assignment& session);
    void send_command(const msg::Assignment& session, const msg::SimState& sim);
    void send_target(const msg::Assignment& session, const Vec3& displacement, double gripper);
    void end(Result<void> result, std::uint64_t SimulatedOperatorCounters::*counter);
    bool false_alarm(const msg::Assignment& session, const std::optional<msg::SimState>& sim);

    config::OperatorConfig config_;
    std::shared_ptr<dds::Participant> participant_;
    std::unique_ptr<fleet::OperatorAgent> agent_;
    std::optional<dds::Writer<msg::TeleopCommand>> command_writer_;
    std::optional<dds::Reader<msg::RobotState>> state_reader_;
    std::optional<dds::Reader<msg::SimState>> sim_reader_;
    sim::ScriptedExpert recovery_;
    Judgement judgement_;  // control thread only

    mutable std::mutex mutex_;
    std::map<std::string, msg::RobotState> robot_states_;
    std::map<std::string, msg::SimState> sim_states_;
    std::uint64_t malformed_scenes_ = 0;
    SimulatedOperatorCounters counters_;

    // The session being worked (control thread only).
    std::string session_id_;
    Phase phase_ = Phase::none;
    Vec3 takeover_pose_ = Vec3::Zero();
    std::uint32_t takeover_step_ = 0;
    std::chrono::steady_clock::time_point teleop_started_;
    std::optional<std::chrono::steady_clock::time_point> holding_since_;
    int zero_commands_due_ = 0;  // re-anchoring after a hold: zero targets first
    std::uint64_t seq_ = 0;
};

Result<void> SimulatedOperator::Impl::start() {
    auto participant = dds::Participant::create({config_.common.dds.domain_id, config_.common.dds.profile,
                                                 "armada operator " + config_.operator_id, nullptr});
    if (!participant) {
        return participant.error();
    }
    participant_ = std::move(participant).value();
    auto commands = participant_->create_writer<msg::TeleopCommand>();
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
        if (!robot::scene_is_complete(s)) {
            if (malformed_scenes_++ == 0) {
                spdlog::warn("operator '{}': robot '{}': a sim_state sample with {} objects or non-finite values; "
                             "ignored (further ones are not logged)",
                             config_.operator_id, s.robot_id().to_string(), s.object_count());
            }
            return;
        }
        sim_states_[s.robot_id().to_string()] = s;
    };
    auto states = participant_->create_reader<msg::RobotState>(std::move(state_options));
    auto sims = participant_->create_reader<msg::SimState>(std::move(sim_options));
    if (!states || !sims) {
        return !states ? states.error() : sims.error();
    }
    state_reader_.emplace(std::move(states).value());
    sim_reader_.emplace(std::move(sims).value());

    fleet::OperatorAgentOptions options;
    options.operator_id = config_.operator_id;
    options.tasks = config_.tasks;
    options.participant = participant_;
    auto agent = fleet::OperatorAgent::start(options);
    if (!agent) {
        return agent.error();
    }
    agent_ = std::move(agent).value();
    return success();
}

void SimulatedOperator::Impl::end(Result<void> result, std::uint64_t SimulatedOperatorCounters::*counter) {
    if (!result) {
        spdlog::warn("{}", result.error().message);  // the session ended meanwhile
        return;
    }
    std::lock_guard lock(mutex_);
    ++(counters_.*counter);
}

void SimulatedOperator::Impl::run(const std::function<bool()>& stop) {
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / config_.command_rate_hz));
    auto next = std::chrono::steady_clock::now();
    while (!stop()) {
        next += period;
        std::this_thread::sleep_until(next);
        next = std::max(next, std::chrono::steady_clock::now());
        const auto session = agent_->session();
        if (!session) {
            phase_ = Phase::none;
            session_id_.clear();
            continue;
        }
        if (session->assignment_id() != session_id_) {
            session_id_ = session->assignment_id().to_string();
            phase_ = Phase::awaiting_reset;
            std::lock_guard lock(mutex_);
            ++counters_.sessions;
        }
        if (config_.simulated_behaviour == "hold") {
            work_hold(*session, stop);
        } else {
            work_teleop(*session);
        }
    }
}

// Queue tests without robot nodes: the work takes hold_time_s.
void SimulatedOperator::Impl::work_hold(const msg::Assignment& session, const std::function<bool()>& stop) {
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(static_cast<long>(config_.hold_time_s * 1000));
    while (std::chrono::steady_clock::now() < until) {
        if (stop() || !agent_->session() || agent_->session()->assignment_id() != session.assignment_id()) {
            return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    end(agent_->release(dds::parse_verdict(config_.verdict).value_or(msg::VERDICT_SUCCESS)),
        &SimulatedOperatorCounters::accepted);
    phase_ = Phase::finished;
}

void SimulatedOperator::Impl::work_teleop(const msg::Assignment& session) {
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
    switch (phase_) {
        case Phase::none:
        case Phase::finished:
            return;
        case Phase::awaiting_reset:
            // The robot has put the scene back (the simulation restored it): take over from here.
            if (state->mode() == msg::MODE_SCENE_RESET && state->operator_id() == config_.operator_id) {
                if (false_alarm(session, sim)) {
                    phase_ = Phase::finished;
                    return;
                }
                const auto& p = state->ee_pose().position();
                takeover_pose_ = Vec3(p[0], p[1], p[2]);
                takeover_step_ = state->step();
                if (auto taken = agent_->take_over(); !taken) {
                    spdlog::warn("{}", taken.error().message);
                    return;
                }
                {
                    std::lock_guard lock(mutex_);
                    ++counters_.takeovers;
                }
                teleop_started_ = std::chrono::steady_clock::now();
                holding_since_.reset();
                seq_ = 0;
                phase_ = Phase::teleop;
                spdlog::info("operator '{}': took over robot '{}' at step {}", config_.operator_id, robot,
                             takeover_step_);
            }
            return;
        case Phase::teleop:
            break;
    }
    if (!sim) {
        return;
    }
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - teleop_started_).count();
    // Commands go out at command_rate_hz, so a robot holding for long holds for
    // another reason: its episode reached the step cap.
    if (state->mode() != msg::MODE_HOLDING) {
        holding_since_.reset();
    } else if (!holding_since_) {
        holding_since_ = now;
    }
    constexpr double hold_before_giving_up_s = 2.0;
    const bool stuck = holding_since_ &&
                       std::chrono::duration<double>(now - *holding_since_).count() > hold_before_giving_up_s;
    if (sim->task_done()) {
        spdlog::info("operator '{}': robot '{}' finished the task under teleoperation; accepted",
                     config_.operator_id, robot);
        end(agent_->release(msg::VERDICT_SUCCESS), &SimulatedOperatorCounters::accepted);
        phase_ = Phase::finished;
    } else if (config_.hand_back_after_steps > 0 &&
               state->step() >= takeover_step_ + static_cast<std::uint32_t>(config_.hand_back_after_steps)) {
        spdlog::info("operator '{}': handing robot '{}' back to the policy at step {}", config_.operator_id,
                     robot, state->step());
        end(agent_->hand_back(), &SimulatedOperatorCounters::handed_back);
        phase_ = Phase::finished;
    } else if (elapsed > config_.teleop_timeout_s || stuck) {
        spdlog::warn("operator '{}': robot '{}' not done after {:.0f} s of teleoperation{}; failure",
                     config_.operator_id, robot, elapsed, stuck ? " (it holds: the step cap)" : "");
        end(agent_->release(msg::VERDICT_FAILURE), &SimulatedOperatorCounters::gave_up);
        phase_ = Phase::finished;
    } else if (state->mode() == msg::MODE_TELEOP || state->mode() == msg::MODE_HOLDING) {
        // A robot that held (commands late, or the link down) re-anchors on the
        // first command it gets again, taking it as "no displacement". So from
        // its pose the operator sends zero first and keeps its targets true.
        constexpr std::int64_t stale_after_ns = 500'000'000;
        const bool stale = now_ns() - state->stamp_ns() > stale_after_ns;
        if (stale || state->mode() == msg::MODE_HOLDING) {
            const auto& p = state->ee_pose().position();
            takeover_pose_ = Vec3(p[0], p[1], p[2]);
            zero_commands_due_ = 3;
        }
        if (stale) {
            return;  // nothing gets through until the robot's states are fresh again
        }
        if (zero_commands_due_ > 0) {
            --zero_commands_due_;
            send_target(session, Vec3::Zero(), sim->gripper());
        } else {
            send_command(session, *sim);
        }
    }
}

// A person looks at the robot before taking over: was it really failing? The
// simulation's counterfactual at the alert says, through this operator's judgement.
bool SimulatedOperator::Impl::false_alarm(const msg::Assignment& session, const std::optional<msg::SimState>& sim) {
    if (!sim || !sim->counterfactual_known() || !dds::same_episode(sim->episode(), session.episode()) ||
        judgement_.robot_was_failing(sim->policy_would_succeed())) {
        return false;
    }
    spdlog::info("operator '{}': robot '{}' was not failing at its alert; false alarm, the policy continues",
                 config_.operator_id, session.robot_id().to_string());
    end(agent_->release(msg::VERDICT_FALSE_ALARM), &SimulatedOperatorCounters::false_alarms);
    return true;
}

void SimulatedOperator::Impl::send_target(const msg::Assignment& session, const Vec3& displacement, double gripper) {
    const msg::TeleopCommand c = teleop_command(session, config_.operator_id, ++seq_, displacement, gripper, true);
    if (auto written = command_writer_->write(c); !written) {
        spdlog::error("{}", written.error().message);
        return;
    }
    std::lock_guard lock(mutex_);
    ++counters_.commands;
}

void SimulatedOperator::Impl::send_command(const msg::Assignment& session, const msg::SimState& sim) {
    const RecoveryTarget target = recovery_target(recovery_, sim, takeover_pose_);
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
SimulatedOperator::~SimulatedOperator() { impl_->shutdown(); }
void SimulatedOperator::run(const std::function<bool()>& stop) { impl_->run(stop); }
SimulatedOperatorCounters SimulatedOperator::counters() const { return impl_->counters(); }

}  // namespace armada::operator_app
