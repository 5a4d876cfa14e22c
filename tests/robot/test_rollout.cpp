// The robot's rollout state machine with the simulation behind it, without
// DDS: rewinds, takeovers and teleop commands, and the episode store.

#include <catch2/catch.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>

#include "armada/episode_store/episode_store.hpp"
#include "armada/policy/visuomotor_policy.hpp"
#include "armada/robot/rollout.hpp"
#include "armada/robot/sim_backend.hpp"
#include "armada/sim/episodes.hpp"
#include "mujoco_faults.hpp"
#include "process.hpp"

namespace episode_store = armada::episode_store;

namespace {

namespace msg = armada::msg;
namespace robot = armada::robot;
namespace sim = armada::sim;
using robot::Mode;
using robot::Vec3;

constexpr std::int64_t period_ns = 100'000'000;

// The state machine's positions are checked to 1e-9 against what it
// commanded: the planar world, whose arm is where it is told to be. (A
// physical arm tracks within a millimetre; the process tests run on MuJoCo.)
constexpr auto engine = sim::Engine::planar;

// Demonstrations as `armada sim demos` writes them.
std::string write_demos(const std::string& name) {
    const std::string dir = armada::test::scratch_dir("robot-" + name);
    std::filesystem::create_directories(dir + "/episodes");
    const sim::Encoder encoder;
    for (std::uint32_t n = 0; n < 12; ++n) {
        const auto record = sim::run_expert_episode(sim::Task::pick_place, 1 + n, encoder, 160, engine);
        REQUIRE(sim::write_episode(record, fmt::format("{}/episodes/episode_{:04}.json", dir, n)).ok());
    }
    return dir;
}

// A robot with the simulation, its clock advanced by hand.
struct Bench {
    explicit Bench(const std::string& name, const std::string& force = "none", bool store = true,
                   const std::string& policy_file = "") {
        dir = write_demos(name);
        armada::config::SimBackendSettings settings;
        settings.demos = dir;
        armada::config::PolicySettings policy_settings;
        if (!policy_file.empty()) {
            policy_settings.kind = armada::config::PolicyKind::torchscript;
            policy_settings.file = policy_file;
        }
        settings.seed = 7;
        settings.engine = engine;
        settings.failures.force = armada::parse_choice(armada::sim::failure_modes, force).value();
        auto created = robot::SimBackend::create("pick_place", settings, 64, 64);
        REQUIRE(created.ok());
        backend = std::move(created).value();
        auto created_policy = robot::SimPolicy::create(*backend, policy_settings, settings, 64, 64);
        INFO((created_policy.ok() ? std::string() : created_policy.error().message));
        REQUIRE(created_policy.ok());
        policy = std::move(created_policy).value();
        robot::RolloutSettings& s = settings_used;
        s.robot_id = "r1";
        s.task = "pick_place";
        s.max_steps = 160;
        s.episodes = 1;
        s.data_dir = store ? dir + "/store" : "";
        s.workspace_min = Vec3(-0.4, -0.4, 0.02);
        s.workspace_max = Vec3(0.4, 0.4, 0.4);
        rollout = std::make_unique<robot::Rollout>(s, *backend, *policy);
    }

    robot::RolloutOutputs tick() {
        now += period_ns;
        rollout->tick(now);
        auto out = rollout->take_outputs();
        for (const auto& e : out.events) events.push_back(e);
        if (out.embedding) embeddings.push_back(*out.embedding);
        for (const auto& r : out.queue.requests) requests.push_back(r);
        if (out.reference) references.push_back(*out.reference);
        return out;
    }

    void run_until(const std::function<bool()>& condition, int max_ticks = 2000) {
        for (int n = 0; n < max_ticks && !condition(); ++n) {
            tick();
        }
        REQUIRE(condition());
    }

    msg::FailureAlert alert(int step, int rewind_step) const {
        msg::FailureAlert a;
        a.robot_id("r1");
        a.episode(rollout->episode());
        a.segment(rollout->segment());
        a.step(static_cast<std::uint32_t>(step));
        a.detector("float");
        a.index(0.5);
        a.threshold(0.2);
        a.rewind_step(static_cast<std::uint32_t>(rewind_step));
        return a;
    }

    // For the robot's latest request.
    msg::Assignment assignment(const std::string& op, const std::string& id,
                               msg::AssignmentState state = msg::ASSIGNMENT_ACTIVE) const {
        msg::Assignment a;
        a.robot_id("r1");
        a.assignment_id(id);
        a.request_id(requests.empty() ? std::string() : requests.back().request_id().to_string());
        a.operator_id(op);
        a.state(state);
        return a;
    }

    // Offered, accepted by the robot, active.
    void assign(const std::string& op, const std::string& id) {
        rollout->on_assignment(assignment(op, id, msg::ASSIGNMENT_OFFERED), now);
        rollout->on_assignment(assignment(op, id), now);
    }

    msg::EpisodeEvent operator_event(const std::string& op, msg::EpisodeEventKind kind,
                                     msg::Verdict verdict = msg::VERDICT_NONE, const std::string& session = "") const {
        msg::EpisodeEvent e;
        e.robot_id("r1");
        e.episode(rollout->episode());
        e.kind(kind);
        e.verdict(verdict);
        e.source_id(op);
        e.assignment_id(session);
        return e;
    }

    msg::OperatorStatus status(const std::string& op, msg::OperatorState state, const std::string& ended = "",
                               msg::Verdict verdict = msg::VERDICT_NONE, bool handed_back = false) const {
        msg::OperatorStatus s;
        s.operator_id(op);
        s.state(state);
        s.last_ended().robot_id(ended.empty() ? "" : "r1");
        s.last_ended().assignment_id(ended);
        s.last_ended().outcome().verdict(verdict);
        s.last_ended().outcome().handed_back(handed_back);
        return s;
    }

    msg::TeleopCommand command(const std::string& op, const std::string& id, std::uint64_t seq, Vec3 target,
                               bool clutch = true) const {
        msg::TeleopCommand c;
        c.robot_id("r1");
        c.operator_id(op);
        c.assignment_id(id);
        c.seq(seq);
        c.stamp_ns(now);
        c.target().position({target.x(), target.y(), target.z()});
        c.gripper(0.0F);
        c.clutch(clutch);
        return c;
    }

    // Policy steps until `step`, an alert raised at it, the rewind, an operator
    // assigned, the takeover.
    void take_over_at(int step, int rewind_step, const std::string& op = "op1", const std::string& id = "a1") {
        run_until([&] { return rollout->step() >= step; });
        rollout->on_alert(alert(step, rewind_step), now);
        run_until([&] { return rollout->mode() == Mode::waiting_for_operator; });
        assign(op, id);
        REQUIRE(rollout->mode() == Mode::scene_reset);
        rollout->on_operator_event(operator_event(op, msg::EVENT_TAKEOVER_START, msg::VERDICT_NONE, id), now);
        REQUIRE(rollout->mode() == Mode::teleop);
    }

    Vec3 position() const { return backend->state().position; }

    std::string dir;
    robot::RolloutSettings settings_used;
    std::unique_ptr<robot::SimBackend> backend;
    std::unique_ptr<robot::SimPolicy> policy;
    std::unique_ptr<robot::Rollout> rollout;
    std::int64_t now = 1'000'000'000'000;
    std::vector<msg::EpisodeEvent> events;
    std::vector<msg::PolicyEmbedding> embeddings;
    std::vector<msg::InterventionRequest> requests;
    std::vector<msg::RewindReference> references;
};

// The simulation, whose moves fail while `failing` is set: an arm driver's fault.
class FaultyArm final : public robot::RobotBackend {
public:
    explicit FaultyArm(robot::RobotBackend& arm) : arm_(arm) {}

    std::string name() const override { return "faulty " + arm_.name(); }
    robot::ArmState state() const override { return arm_.state(); }
    robot::ArmLimits limits() const override { return arm_.limits(); }
    std::optional<double> step_duration_s() const override { return arm_.step_duration_s(); }
    armada::Result<void> move(const robot::MotionCommand& command) override {
        if (failing) return armada::Error{"driver fault"};
        return arm_.move(command);
    }
    armada::Result<robot::CameraFrames> capture() override { return arm_.capture(); }
    armada::Result<void> start_episode(std::uint32_t episode) override { return arm_.start_episode(episode); }
    void mark_step(int step) override { arm_.mark_step(step); }
    void scene_reset(int step) override { arm_.scene_reset(step); }
    std::optional<bool> task_done() const override { return arm_.task_done(); }
    nlohmann::json ground_truth() const override { return arm_.ground_truth(); }
    std::vector<double> scene_features() const override { return arm_.scene_features(); }

    bool failing = false;

private:
    robot::RobotBackend& arm_;
};

std::vector<msg::EpisodeEventKind> kinds(const std::vector<msg::EpisodeEvent>& events) {
    std::vector<msg::EpisodeEventKind> out;
    for (const auto& e : events) out.push_back(e.kind());
    return out;
}

}  // namespace

TEST_CASE(
    "a policy episode publishes one embedding per step and ends with its ground truth, never a verdict of its own on a "
    "failure") {
    Bench bench("clean");
    bench.run_until([&] { return bench.rollout->mode() == Mode::finished; });
    const auto& e = bench.embeddings;
    REQUIRE(!e.empty());
    for (std::size_t i = 0; i < e.size(); ++i) {
        CHECK(e[i].step() == i + 1);
        CHECK(e[i].segment() == 0);
        CHECK_FALSE(e[i].human_control());
        CHECK(e[i].embedding().size() == 64);
    }
    const bool done = bench.backend->task_done().value();
    // Done: the simulation's own success check ends it with a success; at the step cap nobody has judged it yet.
    CHECK(
        kinds(bench.events) ==
        (done ? std::vector<msg::EpisodeEventKind>{msg::EVENT_EPISODE_START, msg::EVENT_EPISODE_END, msg::EVENT_VERDICT}
              : std::vector<msg::EpisodeEventKind>{msg::EVENT_EPISODE_START, msg::EVENT_EPISODE_END}));
    const auto& end = bench.events.at(1);
    CHECK(end.verdict() == (done ? msg::VERDICT_SUCCESS : msg::VERDICT_NONE));
    CHECK(end.truth().known());
    CHECK(end.truth().task_done() == done);
    CHECK(end.truth().policy_would_succeed() == done);  // no alert: the episode itself tells

    auto log = episode_store::read_episode(episode_store::list_episodes(bench.dir + "/store", "r1").at(0));
    REQUIRE(log.ok());
    CHECK(log->steps.size() == e.size());
    CHECK(log->summary->at("verdict") == (done ? "success" : "none"));
    CHECK(log->summary->at("policy_only") == true);
    CHECK(log->summary->at("policy_would_succeed") == done);
    auto jpeg = episode_store::read_image(log->directory, "side", log->steps.back().side);
    REQUIRE(jpeg.ok());
    CHECK((*jpeg)[0] == 0xFF);  // a JPEG's start-of-image marker
    CHECK((*jpeg)[1] == 0xD8);
}

TEST_CASE(
    "an episode at the step cap waits for a reviewer's verdict, which the store keeps, and only the first counts") {
    Bench bench("step-cap", "stall");
    bench.run_until([&] { return bench.rollout->mode() == Mode::finished; });
    REQUIRE(bench.events.size() == 2);
    const auto& end = bench.events.back();
    CHECK(end.kind() == msg::EVENT_EPISODE_END);
    CHECK(end.verdict() == msg::VERDICT_NONE);
    CHECK(end.step() == 160);
    CHECK(end.truth().known());
    CHECK_FALSE(end.truth().task_done());
    CHECK_FALSE(end.truth().policy_would_succeed());
    const std::string folder = episode_store::list_episodes(bench.dir + "/store", "r1").at(0);
    CHECK(episode_store::read_episode(folder)->summary->at("verdict") == "none");

    // Not a verdict that judges an episode, or another robot's: nothing changes.
    bench.rollout->on_operator_event(bench.operator_event("reviewer", msg::EVENT_VERDICT, msg::VERDICT_FALSE_ALARM),
                                     bench.now);
    auto other = bench.operator_event("reviewer", msg::EVENT_VERDICT, msg::VERDICT_SUCCESS);
    other.robot_id("r2");
    bench.rollout->on_operator_event(other, bench.now);
    CHECK(bench.rollout->counters().reviews == 0);

    bench.rollout->on_operator_event(bench.operator_event("reviewer", msg::EVENT_VERDICT, msg::VERDICT_MISSED_FAILURE),
                                     bench.now);
    bench.rollout->on_operator_event(bench.operator_event("someone", msg::EVENT_VERDICT, msg::VERDICT_SUCCESS),
                                     bench.now);
    CHECK(bench.rollout->counters().reviews == 1);
    const auto reviewed = episode_store::read_episode(folder);
    REQUIRE(reviewed.ok());
    CHECK(reviewed->summary->at("verdict") == "missed_failure");
    CHECK(reviewed->summary->at("verdict_source") == "reviewer");
    CHECK(reviewed->summary->at("reviewed") == true);
    CHECK(reviewed->summary->at("steps") == 160);
}

TEST_CASE(
    "an alert plays the policy on in the simulation, and the first alert's answer is the episode's ground truth") {
    Bench bench("counterfactual", "stall");
    CHECK_FALSE(bench.rollout->alert_counterfactual().has_value());
    bench.take_over_at(40, 30);
    // The stalled policy would never have finished.
    REQUIRE(bench.rollout->alert_counterfactual().has_value());
    CHECK_FALSE(*bench.rollout->alert_counterfactual());
    bench.rollout->on_operator_event(bench.operator_event("op1", msg::EVENT_VERDICT, msg::VERDICT_FAILURE, "a1"),
                                     bench.now);
    REQUIRE(bench.rollout->mode() == Mode::finished);
    const auto last = bench.tick();  // takes what the verdict produced
    // The operator's console sees the robot done, not still in teleop; once.
    REQUIRE(last.state.has_value());
    CHECK(last.state->mode() == msg::MODE_EPISODE_DONE);
    CHECK_FALSE(bench.tick().state.has_value());
    const auto end = std::find_if(bench.events.begin(), bench.events.end(),
                                  [](const auto& e) { return e.kind() == msg::EVENT_EPISODE_END; });
    REQUIRE(end != bench.events.end());
    CHECK(end->verdict() == msg::VERDICT_FAILURE);  // the operator's, echoed: no review needed
    CHECK(end->truth().known());
    CHECK_FALSE(end->truth().policy_would_succeed());
    CHECK_FALSE(end->truth().task_done());
    CHECK(std::none_of(bench.events.begin(), bench.events.end(),
                       [](const auto& e) { return e.kind() == msg::EVENT_VERDICT; }));  // the robot gave none
}

TEST_CASE("a rewind retraces the recorded trajectory to exactly t*, within the speed and acceleration limits") {
    Bench bench("rewind");
    bench.run_until([&] { return bench.rollout->step() >= 30; });
    const int t_star = 9;
    auto store_dir = episode_store::list_episodes(bench.dir + "/store", "r1").at(0);
    bench.rollout->on_alert(bench.alert(28, t_star), bench.now);
    REQUIRE(bench.rollout->mode() == Mode::rewinding);
    Vec3 last = bench.position();
    double last_speed = 0.0;
    double max_speed = 0.0;
    double max_speed_change = 0.0;
    bench.run_until([&] {
        if (bench.rollout->mode() != Mode::rewinding) return true;
        const double speed = (bench.position() - last).norm() / 0.1;
        max_speed = std::max(max_speed, speed);
        max_speed_change = std::max(max_speed_change, std::abs(speed - last_speed));
        last = bench.position();
        last_speed = speed;
        return false;
    });
    CHECK(bench.rollout->mode() == Mode::waiting_for_operator);
    CHECK(max_speed <= 0.25 + 1e-9);
    // 1 m/s^2 over one 0.1 s period; measured on chords, so a corner of the
    // recorded path shows as a little extra change.
    CHECK(max_speed_change <= 1.0 * 0.1 * 1.05);

    auto log = episode_store::read_episode(store_dir);
    REQUIRE(log.ok());
    REQUIRE(log->steps.size() == static_cast<std::size_t>(t_star));  // steps after t* left the episode
    const auto& recorded = log->steps.back().pose;                   // the pose after step t*
    CHECK((bench.position() - Vec3(recorded[0], recorded[1], recorded[2])).norm() < 1e-4);
    CHECK(log->rewound.size() == 30 - t_star);
    CHECK(bench.rollout->step() == t_star);
    CHECK(bench.rollout->segment() == 1);
    REQUIRE(bench.requests.size() == 1);
    CHECK(bench.requests[0].rewind_step() == t_star);
    CHECK(bench.requests[0].step() == 28);
    REQUIRE(bench.references.size() == 1);
    CHECK(bench.references[0].rewind_step() == t_star);
    CHECK(!bench.references[0].side_cam().data().empty());
    CHECK(kinds(bench.events).back() == msg::EVENT_REWIND_DONE);
}

TEST_CASE("alerts for another segment, another episode or a step not reached yet are ignored") {
    Bench bench("stale-alerts", "none", false);
    bench.run_until([&] { return bench.rollout->step() >= 10; });
    auto other_segment = bench.alert(5, 1);
    other_segment.segment(3);
    auto other_episode = bench.alert(5, 1);
    other_episode.episode().episode(99);
    auto future = bench.alert(50, 1);
    for (const auto& a : {other_segment, other_episode, future}) {
        bench.rollout->on_alert(a, bench.now);
        CHECK(bench.rollout->mode() == Mode::policy);
    }
    CHECK(bench.rollout->counters().ignored_alerts == 3);
}

TEST_CASE(
    "teleoperation follows commands relative to the takeover pose, clamps to the workspace and ignores bad commands") {
    Bench bench("teleop", "none", false);
    bench.take_over_at(20, 10);
    const Vec3 takeover = bench.position();
    const auto& c = bench.rollout->counters().teleop;

    // A zero command at takeover: no jump.
    bench.rollout->on_teleop(bench.command("op1", "a1", 1, Vec3::Zero()), bench.now);
    bench.tick();
    CHECK((bench.position() - takeover).norm() < 1e-9);
    CHECK(bench.embeddings.back().human_control());
    CHECK(bench.embeddings.back().step() == 11);
    CHECK(bench.embeddings.back().segment() == 1);

    // Speed-limited motion towards takeover + delta.
    bench.rollout->on_teleop(bench.command("op1", "a1", 2, Vec3(0.0, 0.05, 0.0)), bench.now);
    bench.tick();
    CHECK((bench.position() - takeover).norm() == Approx(0.025).margin(1e-9));  // 0.25 m/s of the sim arm
    bench.run_until([&] { return (bench.position() - (takeover + Vec3(0, 0.05, 0))).norm() < 1e-6; }, 10);

    // Out of order, stale, foreign, NaN: nothing moves.
    const Vec3 here = bench.position();
    auto stale = bench.command("op1", "a1", 10, Vec3(0.1, 0.0, 0.0));
    stale.stamp_ns(bench.now - 1'000'000'000);
    auto nan = bench.command("op1", "a1", 11, Vec3(std::nan(""), 0.0, 0.0));
    bench.rollout->on_teleop(bench.command("op1", "a1", 2, Vec3(0.1, 0.0, 0.0)), bench.now);
    bench.rollout->on_teleop(stale, bench.now);
    bench.rollout->on_teleop(bench.command("op2", "a1", 12, Vec3(0.1, 0.0, 0.0)), bench.now);
    bench.rollout->on_teleop(bench.command("op1", "a0", 13, Vec3(0.1, 0.0, 0.0)), bench.now);
    bench.rollout->on_teleop(nan, bench.now);
    bench.tick();
    CHECK((bench.position() - here).norm() < 1e-9);
    CHECK(c.out_of_order == 1);
    CHECK(c.stale == 1);
    CHECK(c.wrong_sender == 2);
    CHECK(c.invalid == 1);

    // Far outside the workspace: clamped to its edge. (The pause above missed
    // the deadline: the first command re-anchors where the arm holds.)
    bench.rollout->on_teleop(bench.command("op1", "a1", 20, Vec3(0.0, 0.05, 0.0)), bench.now);
    bench.tick();
    for (std::uint64_t seq = 21; seq < 60; ++seq) {
        bench.rollout->on_teleop(bench.command("op1", "a1", seq, Vec3(0.0, 0.05, -1.0)), bench.now);
        bench.tick();
    }
    CHECK(bench.position().z() == Approx(0.02).margin(1e-9));
    CHECK(c.clamped > 0);
}

TEST_CASE("missed command deadlines hold the arm, and commands resuming or a clutch re-engaging do not make it jump") {
    Bench bench("deadline", "none", false);
    bench.take_over_at(20, 10);
    bench.rollout->on_teleop(bench.command("op1", "a1", 1, Vec3(0.0, 0.0, 0.02)), bench.now);
    bench.tick();
    bench.tick();
    bench.tick();  // 300 ms without a command: past the 200 ms deadline
    CHECK(bench.rollout->mode() == Mode::holding);
    CHECK(bench.rollout->hold_reason() == robot::HoldReason::command_deadline);
    const Vec3 held = bench.position();
    bench.tick();
    CHECK((bench.position() - held).norm() < 1e-9);

    // Back, with the device somewhere else: the arm continues from where it holds.
    bench.rollout->on_teleop(bench.command("op1", "a1", 2, Vec3(0.3, 0.3, 0.3)), bench.now);
    CHECK(bench.rollout->mode() == Mode::teleop);
    bench.tick();
    CHECK((bench.position() - held).norm() < 1e-9);
    bench.rollout->on_teleop(bench.command("op1", "a1", 3, Vec3(0.3, 0.31, 0.3)), bench.now);
    bench.tick();
    CHECK((bench.position() - (held + Vec3(0, 0.01, 0))).norm() < 1e-9);

    // Clutch released: the device moves, the arm does not; re-engaged: relative again.
    const Vec3 before_clutch = bench.position();
    bench.rollout->on_teleop(bench.command("op1", "a1", 4, Vec3(0.0, 0.0, 0.0), false), bench.now);
    bench.tick();
    CHECK((bench.position() - before_clutch).norm() < 1e-9);
    bench.rollout->on_teleop(bench.command("op1", "a1", 5, Vec3(-0.2, 0.0, 0.0)), bench.now);
    bench.tick();
    CHECK((bench.position() - before_clutch).norm() < 1e-9);
    bench.rollout->on_teleop(bench.command("op1", "a1", 6, Vec3(-0.19, 0.0, 0.0)), bench.now);
    bench.tick();
    CHECK((bench.position() - (before_clutch + Vec3(0.01, 0, 0))).norm() < 1e-9);
}

TEST_CASE("an operator silent for longer than reassign_after is given up once, and the robot waits for another") {
    Bench bench("silent", "none", false);
    bench.take_over_at(20, 10);
    const std::size_t requests_before = bench.requests.size();
    for (int n = 0; n < 150; ++n) {  // 15 s of silence, reassign_after 10 s
        bench.tick();
    }
    REQUIRE(bench.requests.size() == requests_before + 1);  // asked again once
    CHECK(bench.requests.back().reason() == msg::REASON_OPERATOR_LOST);
    CHECK(bench.requests.back().request_id() != bench.requests[requests_before - 1].request_id());
    CHECK(bench.rollout->hold_reason() == robot::HoldReason::operator_lost);
    bench.assign("op2", "a2");
    CHECK(bench.rollout->mode() == Mode::scene_reset);
}

TEST_CASE("a lost operator holds the robot until another one is assigned, who takes over where it stands") {
    Bench bench("lost", "none", false);
    bench.take_over_at(20, 10);
    bench.rollout->on_teleop(bench.command("op1", "a1", 1, Vec3(0.0, 0.02, 0.0)), bench.now);
    bench.tick();
    bench.rollout->on_operator_status(bench.status("op1", msg::OPERATOR_OFFLINE), bench.now);
    CHECK(bench.rollout->mode() == Mode::holding);
    CHECK(bench.rollout->hold_reason() == robot::HoldReason::operator_lost);
    const Vec3 held = bench.position();
    bench.rollout->on_teleop(bench.command("op1", "a1", 2, Vec3(0.1, 0.1, 0.0)), bench.now);  // too late
    bench.tick();
    CHECK((bench.position() - held).norm() < 1e-9);

    bench.assign("op2", "a2");
    CHECK(bench.rollout->mode() == Mode::scene_reset);
    CHECK((bench.position() - held).norm() < 1e-9);  // no second scene reset
    bench.rollout->on_operator_event(bench.operator_event("op1", msg::EVENT_TAKEOVER_START, msg::VERDICT_NONE, "a1"),
                                     bench.now);
    CHECK(bench.rollout->mode() == Mode::scene_reset);  // not from the lost operator
    bench.rollout->on_operator_event(bench.operator_event("op2", msg::EVENT_TAKEOVER_START, msg::VERDICT_NONE, "a2"),
                                     bench.now);
    CHECK(bench.rollout->mode() == Mode::teleop);
    bench.rollout->on_teleop(bench.command("op2", "a2", 1, Vec3(0.0, 0.0, 0.01)), bench.now);
    bench.tick();
    CHECK((bench.position() - (held + Vec3(0, 0, 0.01))).norm() < 1e-9);

    // Handed back: the policy continues the episode in the same segment.
    const int step = bench.rollout->step();
    bench.rollout->on_operator_event(bench.operator_event("op2", msg::EVENT_HAND_BACK, msg::VERDICT_NONE, "a2"),
                                     bench.now);
    CHECK(bench.rollout->mode() == Mode::policy);
    bench.tick();
    CHECK(bench.embeddings.back().step() == static_cast<std::uint32_t>(step + 1));
    CHECK_FALSE(bench.embeddings.back().human_control());
}

TEST_CASE(
    "a session ends at the first message that carries its end, with its verdict, and later copies change nothing") {
    SECTION("the dispatcher's RELEASED first") {
        Bench bench("end-released", "none", false);
        bench.take_over_at(20, 10);
        auto released = bench.assignment("op1", "a1", msg::ASSIGNMENT_RELEASED);
        released.outcome().verdict(msg::VERDICT_DISCARDED);
        bench.rollout->on_assignment(released, bench.now);
        CHECK(bench.rollout->mode() == Mode::finished);  // at once: no grace period waiting for the event
        bench.rollout->on_operator_status(bench.status("op1", msg::OPERATOR_IDLE, "a1", msg::VERDICT_DISCARDED),
                                          bench.now);
        bench.rollout->on_operator_event(bench.operator_event("op1", msg::EVENT_VERDICT, msg::VERDICT_DISCARDED, "a1"),
                                         bench.now);
        CHECK(bench.rollout->counters().episodes == 1);
    }
    SECTION("the operator's status first: a hand-back") {
        Bench bench("end-status", "none", false);
        bench.take_over_at(20, 10);
        bench.rollout->on_operator_status(bench.status("op1", msg::OPERATOR_IDLE, "a1", msg::VERDICT_NONE, true),
                                          bench.now);
        CHECK(bench.rollout->mode() == Mode::policy);
        bench.rollout->on_assignment(bench.assignment("op1", "a1", msg::ASSIGNMENT_RELEASED), bench.now);
        bench.rollout->on_operator_event(bench.operator_event("op1", msg::EVENT_HAND_BACK, msg::VERDICT_NONE, "a1"),
                                         bench.now);
        CHECK(bench.rollout->mode() == Mode::policy);
        CHECK(bench.rollout->session().phase() == armada::fleet::RobotSession::Phase::idle);
    }
    SECTION("released without a verdict: the policy continues at once") {
        Bench bench("end-none", "none", false);
        bench.take_over_at(20, 10);
        bench.rollout->on_assignment(bench.assignment("op1", "a1", msg::ASSIGNMENT_RELEASED), bench.now);
        CHECK(bench.rollout->mode() == Mode::policy);
    }
    SECTION("a late verdict of an earlier session with the same operator does not end the next one") {
        Bench bench("end-late", "none", false);
        bench.take_over_at(20, 10);
        bench.rollout->on_operator_status(bench.status("op1", msg::OPERATOR_IDLE, "a1", msg::VERDICT_FALSE_ALARM),
                                          bench.now);
        REQUIRE(bench.rollout->mode() == Mode::policy);
        bench.run_until([&] { return bench.rollout->step() >= 30; });
        bench.rollout->on_alert(bench.alert(30, 25), bench.now);
        bench.run_until([&] { return bench.rollout->mode() == Mode::waiting_for_operator; });
        bench.assign("op1", "a2");
        REQUIRE(bench.rollout->mode() == Mode::scene_reset);
        bench.rollout->on_operator_event(bench.operator_event("op1", msg::EVENT_VERDICT, msg::VERDICT_FAILURE, "a1"),
                                         bench.now);
        CHECK(bench.rollout->mode() == Mode::scene_reset);
        bench.rollout->on_operator_event(bench.operator_event("op1", msg::EVENT_VERDICT, msg::VERDICT_FAILURE, "a2"),
                                         bench.now);
        CHECK(bench.rollout->mode() == Mode::finished);
    }
}

TEST_CASE(
    "the episode store reads a torn last line, refuses a corrupted one with its line number, and applies rewinds and "
    "late embeddings") {
    const std::string root = armada::test::scratch_dir("robot-store");
    auto writer = episode_store::EpisodeWriter::create(root, "r9", 3, {{"task", "push"}});
    REQUIRE(writer.ok());
    for (int t = 1; t <= 5; ++t) {
        episode_store::StepRecord s;
        s.step = t;
        REQUIRE(writer->append_step(s, {0xFF, 0xD8, static_cast<std::uint8_t>(t)}, {0xFF, 0xD8}).ok());
    }
    REQUIRE(writer->append_event({{"kind", "rewind"}, {"from", 5}, {"to", 2}}).ok());
    episode_store::StepRecord again;
    again.step = 3;
    again.segment = 1;
    again.source = episode_store::ControlSource::intervention;
    REQUIRE(writer->append_step(again, {0xFF, 0xD8, 0x42}, {0xFF, 0xD8}).ok());
    // A policy process's embeddings, after their steps: one kept, one rewound, one of no step stored.
    for (const auto& [step, segment] : {std::pair{2, 0}, std::pair{4, 0}, std::pair{9, 1}}) {
        REQUIRE(writer
                    ->append_event({{"kind", "embedding"},
                                    {"step", step},
                                    {"segment", segment},
                                    {"embedding", std::vector<float>{0.5F, static_cast<float>(step)}}})
                    .ok());
    }
    const std::string dir = writer->directory();
    CHECK(episode_store::next_episode_number(root, "r9") == 4);

    auto log = episode_store::read_episode(dir);
    REQUIRE(log.ok());
    REQUIRE(log->steps.size() == 3);
    CHECK(log->steps[2].source == episode_store::ControlSource::intervention);
    CHECK(log->rewound.size() == 3);
    CHECK((*episode_store::read_image(dir, "side", log->steps[2].side))[2] == 0x42);
    CHECK(log->steps[1].embedding == std::vector<float>{0.5F, 2.0F});
    CHECK(log->steps[0].embedding.empty());
    CHECK(log->rewound[1].embedding == std::vector<float>{0.5F, 4.0F});
    CHECK(log->events.size() == 1);  // the rewind; embeddings are the steps'
    CHECK_FALSE(log->summary.has_value());

    const std::string steps = dir + "/steps.jsonl";
    std::ofstream(steps, std::ios::app) << R"({"kind":"step","step":4,"segm)";  // killed mid-write
    auto torn = episode_store::read_episode(dir);
    REQUIRE(torn.ok());
    CHECK(torn->torn_tail);
    CHECK(torn->steps.size() == 3);

    std::ofstream(steps, std::ios::app) << "\n{\"kind\":\"step\"}\n";
    auto broken = episode_store::read_episode(dir);
    REQUIRE_FALSE(broken.ok());
    CHECK_THAT(broken.error().message, Catch::StartsWith(steps + ":12: "));
}

TEST_CASE(
    "a policy process's embedding is stored with its step, rewound or not, also after the episode ended, and one for a "
    "step not taken, another episode or not finite is refused") {
    Bench bench("late-embeddings");
    bench.run_until([&] { return bench.rollout->step() >= 12; });
    auto late = bench.embeddings[1];  // step 2's
    late.embedding(std::vector<float>{1.0F, 2.0F, 3.0F});
    bench.rollout->on_embedding(late);
    auto future = late;
    future.step(late.step() + 500);
    bench.rollout->on_embedding(future);
    auto other = late;
    other.episode().episode(late.episode().episode() + 1);
    bench.rollout->on_embedding(other);
    auto broken = late;
    broken.embedding(std::vector<float>{1.0F, std::numeric_limits<float>::quiet_NaN()});
    bench.rollout->on_embedding(broken);
    CHECK(bench.rollout->counters().stored_embeddings == 1);
    CHECK(bench.rollout->counters().refused_embeddings == 3);

    // Rewound to step 6: step 10's embedding still lands on step 10, now rewound; the view segment 1 starts from
    // (step 6) is no step's; step 4 of segment 1 was never taken.
    bench.rollout->on_alert(bench.alert(bench.rollout->step(), 6), bench.now);
    bench.run_until([&] { return bench.rollout->mode() == Mode::waiting_for_operator; });
    REQUIRE(bench.rollout->segment() == 1);
    auto rewound = bench.embeddings[9];  // step 10's
    rewound.embedding(std::vector<float>{10.0F});
    bench.rollout->on_embedding(rewound);
    auto segment_start = rewound;
    segment_start.segment(1);
    segment_start.step(6);
    bench.rollout->on_embedding(segment_start);
    auto before_start = segment_start;
    before_start.step(4);
    bench.rollout->on_embedding(before_start);
    CHECK(bench.rollout->counters().stored_embeddings == 2);
    CHECK(bench.rollout->counters().refused_embeddings == 4);

    bench.assign("op1", "a1");
    bench.rollout->on_operator_event(bench.operator_event("op1", msg::EVENT_VERDICT, msg::VERDICT_SUCCESS, "a1"),
                                     bench.now);
    REQUIRE(bench.rollout->mode() == Mode::finished);
    auto last = bench.embeddings[5];  // step 6's, the last one kept, arriving once the episode is over
    last.embedding(std::vector<float>{4.0F});
    bench.rollout->on_embedding(last);
    CHECK(bench.rollout->counters().stored_embeddings == 3);

    const auto episodes = episode_store::list_episodes(bench.dir + "/store", "r1");
    REQUIRE(episodes.size() == 1);
    auto log = episode_store::read_episode(episodes.front());
    REQUIRE(log.ok());
    const auto find = [](const std::vector<episode_store::StepRecord>& steps, int step) {
        const auto found =
            std::find_if(steps.begin(), steps.end(), [&](const auto& s) { return s.step == step && s.segment == 0; });
        REQUIRE(found != steps.end());
        return found->embedding;
    };
    CHECK(find(log->steps, 2) == std::vector<float>{1.0F, 2.0F, 3.0F});
    CHECK(find(log->steps, 6) == std::vector<float>{4.0F});
    CHECK(find(log->rewound, 10) == std::vector<float>{10.0F});
}

TEST_CASE("the robot runs the learned policy from a TorchScript file and publishes its latent") {
    armada::policy::PolicyShape shape;
    shape.embedding_dim = 24;
    shape.horizon = 4;
    shape.image_size = 16;
    shape.channels = 8;
    shape.hidden = 32;
    shape.modes = 2;
    armada::policy::Normalisation n;
    n.proprio_std.fill(1.0F);
    n.action_scale = {0.01F, 0.01F, 0.01F, 0.5F};
    n.action_offset = {0.0F, 0.0F, 0.0F, 0.5F};
    auto model = armada::policy::VisuomotorPolicy::create(shape, n, 1);
    REQUIRE(model.ok());
    const std::string file = armada::test::scratch_dir("robot-policy-file") + "/policy.pt";
    REQUIRE(model->save(file).ok());

    Bench bench("torchscript", "none", false, file);
    bench.run_until([&] { return bench.embeddings.size() >= 6; });
    CHECK(bench.embeddings.back().embedding().size() == 24);  // the policy's latent, not the 64-d encoder's
    bool sampled = false;
    for (const auto& e : bench.embeddings) {
        if (e.action_sample_count() > 0) {
            sampled = true;
            CHECK(e.action_samples().size() ==
                  static_cast<std::size_t>(e.action_sample_count()) * e.action_horizon() * 4);
        }
    }
    CHECK(sampled);
}

TEST_CASE("a robot whose policy file is not a policy is refused at start, naming the key") {
    const std::string dir = armada::test::scratch_dir("robot-bad-policy");
    std::ofstream(dir + "/policy.pt") << "not a policy";
    armada::config::SimBackendSettings settings;
    armada::config::PolicySettings policy_settings;
    policy_settings.kind = armada::config::PolicyKind::torchscript;
    policy_settings.file = dir + "/policy.pt";
    auto backend = robot::SimBackend::create("pick_place", settings, 64, 64);
    REQUIRE(backend.ok());
    auto policy = robot::SimPolicy::create(**backend, policy_settings, settings, 64, 64);
    REQUIRE_FALSE(policy.ok());
    CHECK_THAT(policy.error().message, Catch::Contains("policy.file"));
}

TEST_CASE("a backend that fails move after move ends the episode as interrupted, and the next one starts afresh") {
    Bench bench("faulty");
    FaultyArm arm(*bench.backend);
    robot::RolloutSettings settings = bench.settings_used;
    settings.episodes = 2;
    bench.rollout = std::make_unique<robot::Rollout>(settings, arm, *bench.policy);
    bench.run_until([&] { return bench.rollout->step() >= 5; });
    arm.failing = true;
    const int stuck_at = bench.rollout->step();
    for (int n = 0; n < 9; ++n) bench.tick();  // a second of faults at 10 Hz is tolerated: the arm holds
    CHECK(bench.rollout->step() == stuck_at);
    CHECK(bench.rollout->mode() == Mode::policy);
    CHECK(bench.rollout->counters().failed_moves == 9);
    bench.tick();
    CHECK(bench.rollout->mode() == Mode::idle);
    CHECK(bench.rollout->counters().interrupted_episodes == 1);
    CHECK(bench.rollout->counters().episodes == 1);
    REQUIRE(bench.events.size() == 2);
    CHECK(bench.events[1].kind() == msg::EVENT_EPISODE_END);
    CHECK(bench.events[1].end_reason() == msg::END_STOPPED);
    // What it collected stays on disk: the steps before the fault, as an interrupted episode (no summary).
    auto log = episode_store::read_episode(episode_store::list_episodes(bench.dir + "/store", "r1").at(0));
    REQUIRE(log.ok());
    CHECK(log->steps.size() == static_cast<std::size_t>(stuck_at));
    CHECK_FALSE(log->summary.has_value());

    arm.failing = false;
    bench.run_until([&] { return bench.rollout->episode().episode() == 1 && bench.rollout->step() >= 3; });
    CHECK(bench.rollout->counters().failed_moves == 10);
    CHECK(bench.events.at(2).kind() == msg::EVENT_EPISODE_START);
    CHECK(bench.events.at(2).episode().episode() == 1);
}

TEST_CASE("a backend that fails while an operator serves the robot holds the episode for them") {
    Bench bench("faulty-served", "none", false);
    FaultyArm arm(*bench.backend);
    bench.rollout = std::make_unique<robot::Rollout>(bench.settings_used, arm, *bench.policy);
    bench.take_over_at(6, 2);
    arm.failing = true;
    for (int n = 0; n < 30; ++n) bench.tick();
    // Still theirs (holding: no command came within the deadline), not ended.
    CHECK(bench.rollout->mode() == Mode::holding);
    CHECK(bench.rollout->session().phase() == armada::fleet::RobotSession::Phase::served);
    CHECK(bench.rollout->counters().interrupted_episodes == 0);
    CHECK(bench.rollout->counters().failed_moves == 30);
}

TEST_CASE("a backend that fails while the robot waits for an operator ends the episode and withdraws its request") {
    Bench bench("faulty-waiting", "none", false);
    FaultyArm arm(*bench.backend);
    bench.rollout = std::make_unique<robot::Rollout>(bench.settings_used, arm, *bench.policy);
    bench.run_until([&] { return bench.rollout->step() >= 6; });
    bench.rollout->on_alert(bench.alert(6, 2), bench.now);
    bench.run_until([&] { return bench.rollout->mode() == Mode::waiting_for_operator; });
    REQUIRE(bench.rollout->session().phase() == armada::fleet::RobotSession::Phase::waiting);
    arm.failing = true;
    bench.run_until([&] { return bench.rollout->mode() != Mode::waiting_for_operator; }, 10);
    CHECK(bench.rollout->mode() == Mode::finished);  // its one episode
    CHECK(bench.rollout->counters().interrupted_episodes == 1);
    CHECK(bench.rollout->session().phase() == armada::fleet::RobotSession::Phase::idle);
}

TEST_CASE("the simulated arm returns MuJoCo's fatal error from move as an error, and moves on after it") {
    armada::config::SimBackendSettings settings;
    settings.engine = armada::sim::Engine::mujoco;
    settings.seed = 7;
    auto created = robot::SimBackend::create("pick_place", settings, 64, 64);
    REQUIRE(created.ok());
    robot::SimBackend& arm = *created.value();
    REQUIRE(arm.start_episode(0).ok());
    const robot::ArmState start = arm.state();
    const robot::MotionCommand down{start.position - Vec3(0.0, 0.0, 0.02), 0.0};
    {
        const armada::test::OverflowMujocoStack overflow;
        const auto moved = arm.move(down);
        REQUIRE_FALSE(moved.ok());
        CHECK_THAT(moved.error().message, Catch::Contains("step 0") && Catch::Contains("MuJoCo: "));
    }
    CHECK(arm.state().position == start.position);
    REQUIRE(arm.move(down).ok());
    CHECK(arm.state().position.z() < start.position.z() - 0.01);
}

TEST_CASE("a robot stopped mid-episode abandons it and tells its viewers it is done") {
    Bench bench("stopped");
    bench.run_until([&] { return bench.rollout->step() >= 5; });
    REQUIRE(bench.rollout->mode() == Mode::policy);
    bench.rollout->stop(bench.now);
    CHECK(bench.rollout->mode() == Mode::finished);
    auto out = bench.rollout->take_outputs();
    REQUIRE(out.state.has_value());
    CHECK(out.state->mode() == msg::MODE_EPISODE_DONE);
    REQUIRE(!out.events.empty());
    CHECK(out.events.back().kind() == msg::EVENT_EPISODE_END);
    CHECK(out.events.back().end_reason() == msg::END_STOPPED);
    bench.rollout->tick(bench.now + 1);
    CHECK_FALSE(bench.rollout->take_outputs().state.has_value());
}
