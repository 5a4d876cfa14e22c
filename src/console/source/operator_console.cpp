#include "armada/console/operator_console.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/highgui.hpp>

#include <atomic>
#include <mutex>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/console/teleop_device.hpp"
#include "armada/dds/participant.hpp"
#include "armada/fleet/operator_agent.hpp"
#include "armada/operator_app/console_render.hpp"
#include "armada/operator_app/fleet_model.hpp"
#include "armada/operator_app/teleop_command.hpp"

namespace armada::console {

namespace fdds = eprosima::fastdds::dds;
using Vec3 = Eigen::Vector3d;

namespace {

constexpr const char* window_title = "armada operator";
constexpr double max_offset_m =
    1.0;  // a command farther from the takeover pose is clamped (the robot clamps to its workspace)
constexpr double force_feedback_gain = 0.5;  // robot newtons to handle newtons

template <class T>
Result<void> subscribe(dds::Participant& participant, std::optional<dds::Reader<T>>& reader,
                       std::function<void(const T&, const fdds::SampleInfo&)> on_sample) {
    dds::ReaderOptions<T> options;
    options.on_sample = std::move(on_sample);
    auto created = participant.create_reader<T>(std::move(options));
    if (!created) {
        return created.error();
    }
    reader.emplace(std::move(created).value());
    return success();
}

}  // namespace

class OperatorConsole::Impl {
public:
    explicit Impl(const config::OperatorConfig& config) : config_(config) {}

    Result<void> start();
    void run(const std::function<bool()>& stop);
    std::string duplicate_of_;  // set by run() when it stops for a duplicate id
    void shutdown();

private:
    void stream_commands();
    bool handle_key(int key);
    void act(Result<void> result, const std::string& what);
    operator_app::ConsoleStatus status() const;

    config::OperatorConfig config_;
    operator_app::FleetModel model_;
    std::shared_ptr<dds::Participant> participant_;
    std::unique_ptr<fleet::OperatorAgent> agent_;
    std::optional<dds::Writer<msg::TeleopCommand>> command_writer_;
    std::optional<dds::Reader<msg::RobotState>> states_;
    std::optional<dds::Reader<msg::FloatIndex>> indices_;
    std::optional<dds::Reader<msg::FailureAlert>> alerts_;
    std::optional<dds::Reader<msg::InterventionRequest>> requests_;
    std::optional<dds::Reader<msg::DispatchStatus>> dispatchers_;
    std::optional<dds::Reader<msg::Observation>> observations_;
    std::optional<dds::Reader<msg::RewindReference>> references_;
    std::optional<dds::Reader<msg::SimState>> scenes_;
    std::unique_ptr<TeleopDevice> device_;

    mutable std::mutex mutex_;  // guards what the window, the command stream and DDS threads share
    std::string device_problem_;
    std::string notice_;
    Vec3 takeover_pose_ = Vec3::Zero();
    std::uint64_t seq_ = 0;
    DeviceSample last_sample_;
    std::atomic<bool> stopping_{false};
    std::thread streamer_;
    std::size_t robots_shown_ = 0;
};

Result<void> OperatorConsole::Impl::start() {
    auto participant = dds::Participant::create({.domain_id = config_.common.dds.domain_id,
                                                 .profile = config_.common.dds.profile,
                                                 .name = "armada operator " + config_.operator_id,
                                                 .writes_in = dds::operator_partition(config_.operator_id),
                                                 .exclusive = true});
    if (!participant) {
        return participant.error();
    }
    participant_ = std::move(participant).value();
    auto& p = *participant_;
    const auto valid = [](const fdds::SampleInfo& info) { return info.valid_data; };
    for (const Result<void>&subscribed :
         {subscribe<msg::RobotState>(p, states_,
                                     [this, valid](const auto&s, const auto&i) {
                                         if (valid(i)) model_.on_state(s);
                                     }),
          subscribe<msg::FloatIndex>(p, indices_,
                                     [this, valid](const auto&s, const auto&i) {
                                         if (valid(i)) model_.on_index(s);
                                     }),
          subscribe<msg::FailureAlert>(p, alerts_,
                                       [this, valid](const auto&s, const auto&i) {
                                           if (valid(i)) model_.on_alert(s);
                                       }),
          subscribe<msg::InterventionRequest>(p, requests_,
                                              [this](const auto&s, const auto&i) {
                                                  // Withdrawn (served, cancelled) or its robot gone.
                                                  model_.on_request(s, i.valid_data && !s.withdrawn());
                                              }),
          subscribe<msg::DispatchStatus>(p, dispatchers_,
                                         [this, valid](const auto&s, const auto&i) {
                                             if (valid(i)) model_.on_dispatch_status(s);
                                         }),
          subscribe<msg::Observation>(p, observations_,
                                      [this, valid](const auto&s, const auto&i) {
                                          if (valid(i)) model_.on_observation(s);
                                      }),
          subscribe<msg::RewindReference>(p, references_,
                                          [this, valid](const auto&s, const auto&i) {
                                              if (valid(i)) model_.on_reference(s);
                                          }),
          subscribe<msg::SimState>(p, scenes_, [this, valid](const auto&s, const auto&i) {
              if (valid(i)) model_.on_sim_state(s);
          })}) {
        if (!subscribed) {
            return subscribed.error();
        }
    }
    auto commands = participant_->create_writer<msg::TeleopCommand>();
    if (!commands) {
        return commands.error();
    }
    command_writer_.emplace(std::move(commands).value());

    auto device = make_device(config_.device);
    if (!device) {
        // The console still shows the fleet; a takeover says why it cannot start.
        device_problem_ = device.error().message;
        spdlog::error("{}", device_problem_);
    } else {
        device_ = std::move(device).value();
    }

    fleet::OperatorAgentOptions options;
    options.operator_id = config_.operator_id;
    options.tasks = config_.tasks;
    options.participant = participant_;
    options.on_session_start = [this](const msg::Assignment& a) {
        model_.set_session_robot(a.robot_id().to_string());
        std::lock_guard lock(mutex_);
        notice_ = fmt::format("robot {} assigned to you", a.robot_id().to_string());
    };
    options.on_session_end = [this](const msg::Assignment& a, msg::AssignmentState how) {
        std::lock_guard lock(mutex_);
        notice_ = fmt::format("session with {} {}", a.robot_id().to_string(),
                              how == msg::ASSIGNMENT_RELEASED ? "ended" : "revoked");
    };
    auto agent = fleet::OperatorAgent::start(options);
    if (!agent) {
        return agent.error();
    }
    agent_ = std::move(agent).value();
    streamer_ = std::thread([this] { stream_commands(); });
    return success();
}

// The command stream: the device's handle, relative to its zero at the
// takeover, scaled, with a sequence number and the send time (the robot
// refuses it once older than its deadline).
void OperatorConsole::Impl::stream_commands() {
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / config_.command_rate_hz));
    auto next = std::chrono::steady_clock::now();
    while (!stopping_) {
        next += period;
        std::this_thread::sleep_until(next);
        next = std::max(next, std::chrono::steady_clock::now());
        const auto session = agent_->session();
        const bool taking_over = session && agent_->taken_over();
        Vec3 takeover_pose;
        {
            std::lock_guard lock(mutex_);
            takeover_pose = takeover_pose_;
        }
        if (!taking_over || !device_) {
            continue;
        }
        DeviceContext context;
        context.robot = model_.robot_state(session->robot_id().to_string());
        context.scene = model_.session_scene();
        context.takeover_pose = takeover_pose;
        auto sample = device_->poll(context);
        if (!sample) {
            std::lock_guard lock(mutex_);
            if (device_problem_ != sample.error().message) {
                spdlog::error("{}", sample.error().message);
            }
            device_problem_ = sample.error().message;
            continue;
        }
        const Vec3 target = (sample->position * config_.scaling).cwiseMax(-max_offset_m).cwiseMin(max_offset_m);
        std::uint64_t seq = 0;
        {
            std::lock_guard lock(mutex_);
            seq = ++seq_;
            last_sample_ = *sample;
            device_problem_.clear();
        }
        const msg::TeleopCommand c =
            operator_app::teleop_command(*session, config_.operator_id, seq, target, sample->gripper, sample->clutch);
        if (auto written = command_writer_->write(c); !written) {
            spdlog::error("{}", written.error().message);
        }
        if (device_->has_force_feedback() && context.robot) {
            const auto& w = context.robot->wrench();
            device_->render_force(Vec3(w[0], w[1], w[2]) * force_feedback_gain);
        }
    }
}

void OperatorConsole::Impl::act(Result<void> result, const std::string& what) {
    std::lock_guard lock(mutex_);
    notice_ = result ? what : result.error().message;
    if (result) {
        spdlog::info("operator '{}': {}", config_.operator_id, what);
    } else {
        spdlog::warn("operator '{}': {}", config_.operator_id, result.error().message);
    }
}

// False when the operator quits.
bool OperatorConsole::Impl::handle_key(int key) {
    if (key == 'q' || key == 27) {
        return false;
    }
    const auto session = agent_->session();
    const bool taking_over = session && agent_->taken_over();
    if (!session) {
        if (key == 'i' || key == 'p') {
            const bool away = key == 'p';
            agent_->set_away(away);
            act(success(), away ? "away: no robots are assigned to you" : "idle: robots may be assigned to you");
        }
        return true;
    }
    const std::string robot = session->robot_id().to_string();
    if (taking_over) {
        switch (key) {
            case 13:
            case 10:
                act(agent_->release(msg::VERDICT_SUCCESS), fmt::format("accepted robot {}'s episode", robot));
                return true;
            case 'x':
                act(agent_->release(msg::VERDICT_DISCARDED), fmt::format("discarded robot {}'s takeover", robot));
                return true;
            case 'h': act(agent_->hand_back(), fmt::format("handed robot {} back to its policy", robot)); return true;
            default:
                if (device_) device_->on_key(key);
                return true;
        }
    }
    switch (key) {
        case 't': {
            if (!device_) {
                act(Error{"cannot take over: " + device_problem_}, "");
                return true;
            }
            const std::optional<msg::RobotState> state = model_.robot_state(robot);
            if (!state || state->mode() != msg::MODE_SCENE_RESET) {
                act(Error{fmt::format("robot {} is not ready for a takeover ({})", robot,
                                      state ? operator_app::mode_label(state->mode()) : "no state yet")},
                    "");
                return true;
            }
            auto taken = agent_->take_over();
            if (taken) {
                const auto& p = state->ee_pose().position();
                device_->recentre();
                std::lock_guard lock(mutex_);
                takeover_pose_ = Vec3(p[0], p[1], p[2]);
                seq_ = 0;
            }
            act(std::move(taken), fmt::format("took over robot {}", robot));
            return true;
        }
        case '1': act(agent_->release(msg::VERDICT_SUCCESS), fmt::format("robot {}: success", robot)); return true;
        case '2': act(agent_->release(msg::VERDICT_FAILURE), fmt::format("robot {}: failure", robot)); return true;
        case '3':
            act(agent_->release(msg::VERDICT_FALSE_ALARM),
                fmt::format("robot {}: false alarm, the policy continues", robot));
            return true;
        default: return true;
    }
}

operator_app::ConsoleStatus OperatorConsole::Impl::status() const {
    operator_app::ConsoleStatus s;
    s.operator_id = config_.operator_id;
    s.device = device_ ? device_->name() : std::string(config::name_of(config::devices, config_.device));
    s.session = agent_->session();
    s.taking_over = s.session && agent_->taken_over();
    s.now_ns = now_ns();
    const bool away = agent_->away();
    std::lock_guard lock(mutex_);
    s.device_problem = device_problem_;
    s.state = s.session ? "busy" : (away ? "away" : "idle");
    s.commands_sent = seq_;
    s.clutch = last_sample_.clutch;
    s.gripper = last_sample_.gripper;
    s.notice = notice_;
    return s;
}

void OperatorConsole::Impl::run(const std::function<bool()>& stop) {
    // No toolbar or status bar (Qt's normal GUI adds zoom buttons an operator does not need).
    cv::namedWindow(window_title, cv::WINDOW_AUTOSIZE | cv::WINDOW_GUI_NORMAL);
    cv::moveWindow(window_title, 0, 0);
    while (!stop()) {
        if (const auto conflict = participant_->identity_conflict(); conflict && conflict->other_is_older) {
            duplicate_of_ = conflict->other_name;
            break;
        }
        const operator_app::FleetSnapshot fleet = model_.snapshot();
        if (fleet.robots.size() != robots_shown_) {
            robots_shown_ = fleet.robots.size();
            spdlog::info("fleet view: {} robot(s)", robots_shown_);
        }
        cv::imshow(window_title, operator_app::render_console(fleet, status()));
        const int key = cv::waitKey(33);
        if (key >= 0 && !handle_key(key & 0xFF)) {
            break;
        }
        if (cv::getWindowProperty(window_title, cv::WND_PROP_VISIBLE) < 1.0) {
            break;  // closed by the operator
        }
    }
    cv::destroyAllWindows();
}

void OperatorConsole::Impl::shutdown() {
    stopping_ = true;
    if (streamer_.joinable()) {
        streamer_.join();
    }
    agent_.reset();
}

Result<std::unique_ptr<OperatorConsole>> OperatorConsole::start(const config::OperatorConfig& config) {
    auto impl = std::make_unique<Impl>(config);
    if (auto started = impl->start(); !started) {
        impl->shutdown();
        return started.error();
    }
    return std::unique_ptr<OperatorConsole>(new OperatorConsole(std::move(impl)));
}

OperatorConsole::OperatorConsole(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OperatorConsole::~OperatorConsole() {
    impl_->shutdown();
}
void OperatorConsole::run(const std::function<bool()>& stop) {
    impl_->run(stop);
}

std::string OperatorConsole::duplicate_of() const {
    return impl_->duplicate_of_;
}

}  // namespace armada::console
