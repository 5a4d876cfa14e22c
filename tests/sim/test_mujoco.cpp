// The world on MuJoCo: the arm does the tasks under the scripted expert,
// restore() continues bit for bit, copies are independent, the cameras
// render without a display, injected failures play out in the physics, and
// a broken scene file or a MuJoCo error is an error that names it.

#include <catch2/catch.hpp>

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "armada/sim/camera.hpp"
#include "armada/sim/controllers.hpp"
#include "armada/sim/episodes.hpp"
#include "mujoco/physics.hpp"  // the engine's internals, for the state round trip
#include "mujoco_faults.hpp"
#include "process.hpp"

namespace {

namespace sim = armada::sim;

sim::ScriptedExpert expert_for(std::uint32_t seed) {
    std::mt19937 rng(seed);
    return sim::ScriptedExpert(sim::random_style(rng), seed);
}

// Runs the expert until success or the task's step limit; returns the steps taken.
int run_expert(sim::World& world, std::uint32_t seed) {
    auto expert = expert_for(seed);
    int steps = 0;
    while (steps < sim::default_max_steps(world.state().task) && !world.success()) {
        world.step(expert.act(world.state()));
        ++steps;
    }
    return steps;
}

double mean_brightness(const cv::Mat& image) {
    const cv::Scalar mean = cv::mean(image);
    return (mean[0] + mean[1] + mean[2]) / 3.0;
}

// Points ARMADA_CONFIG_DIR elsewhere for one test, and back afterwards.
class ConfigDirOverride {
public:
    explicit ConfigDirOverride(const std::filesystem::path& dir) {
        if (const char* old = std::getenv("ARMADA_CONFIG_DIR")) {
            previous_ = old;
        }
        setenv("ARMADA_CONFIG_DIR", dir.c_str(), 1);
    }
    ~ConfigDirOverride() {
        if (previous_) {
            setenv("ARMADA_CONFIG_DIR", previous_->c_str(), 1);
        } else {
            unsetenv("ARMADA_CONFIG_DIR");
        }
    }
    ConfigDirOverride(const ConfigDirOverride&) = delete;
    ConfigDirOverride& operator=(const ConfigDirOverride&) = delete;

private:
    std::optional<std::string> previous_;
};

}  // namespace

TEST_CASE("MuJoCo world: the scripted expert places the block, pushes the puck and opens the drawer") {
    const auto task = GENERATE(sim::Task::pick_place, sim::Task::push, sim::Task::drawer);
    const auto seed = GENERATE(as<std::uint32_t>{}, 11U, 12U, 13U);
    sim::World world(task, seed, {}, sim::Engine::mujoco);
    CAPTURE(sim::task_name(task), seed);
    const int steps = run_expert(world, seed);
    REQUIRE(world.success());
    CHECK(steps < sim::default_max_steps(task));
    CHECK(world.state().objects[0].upright);
    CHECK(world.state().failure_step == -1);
}

TEST_CASE("MuJoCo world: restore() continues bit for bit") {
    sim::World world(sim::Task::pick_place, 21, {}, sim::Engine::mujoco);
    auto expert = expert_for(21);
    for (int s = 0; s < 25; ++s) {
        world.step(expert.act(world.state()));
    }
    const sim::SceneState snapshot = world.snapshot();
    std::vector<sim::Action> actions;
    std::vector<std::vector<double>> states;
    for (int s = 0; s < 20; ++s) {
        actions.push_back(expert.act(world.state()));
        world.step(actions.back());
        states.push_back(world.state().physics.state);
    }
    REQUIRE(states.back() != snapshot.physics.state);  // the scene moved on

    world.restore(snapshot);
    REQUIRE(world.state().physics.state == snapshot.physics.state);
    for (std::size_t s = 0; s < actions.size(); ++s) {
        world.step(actions[s]);
        REQUIRE(world.state().physics.state == states[s]);
    }
}

TEST_CASE("MuJoCo physics: a state saved mid-way and restored into fresh data continues bit for bit") {
    namespace mj = armada::sim::mujoco;
    const sim::World world(sim::Task::pick_place, 29, {}, sim::Engine::mujoco);
    const auto& model = world.state().physics.model;
    const mj::ArmVector home = Eigen::Map<const mj::ArmVector>(world.state().physics.joint_targets.data());
    mj::ArmVector reach = home;
    reach(1) += 0.2;  // the shoulder swings: the arm moves, the objects rest in contact
    mj::PhysicsData straight(model);
    straight.restore(world.state().physics.state);
    for (int s = 0; s < 10; ++s) {
        mj::advance(straight, s % 2 == 0 ? home : reach, s % 2 == 0 ? reach : home, 0.03, 0.1);
    }
    mj::PhysicsData resumed(model);
    resumed.restore(straight.state());
    for (int s = 10; s < 20; ++s) {
        const mj::ArmVector& from = s % 2 == 0 ? home : reach;
        const mj::ArmVector& to = s % 2 == 0 ? reach : home;
        mj::advance(straight, from, to, 0.03, 0.1);
        mj::advance(resumed, from, to, 0.03, 0.1);
        REQUIRE(resumed.state() == straight.state());
    }
}

TEST_CASE("MuJoCo world: a copy steps on its own, and equal inputs give equal scenes") {
    sim::World world(sim::Task::push, 22, {}, sim::Engine::mujoco);
    sim::World copy = world;
    const auto before = world.state().physics.state;
    const sim::Action action{sim::Vec3(0.02, 0.01, -0.02), 0.0};
    for (int s = 0; s < 5; ++s) {
        copy.step(action);
    }
    REQUIRE(world.state().physics.state == before);
    for (int s = 0; s < 5; ++s) {
        world.step(action);
    }
    REQUIRE(world.state().physics.state == copy.state().physics.state);

    sim::World same_seed(sim::Task::push, 22, {}, sim::Engine::mujoco);
    REQUIRE(same_seed.state().physics.state == before);
    sim::World other_seed(sim::Task::push, 23, {}, sim::Engine::mujoco);
    REQUIRE(other_seed.state().physics.state != before);
}

TEST_CASE("MuJoCo world: both cameras render headless and see the scene change") {
    sim::World world(sim::Task::pick_place, 24, {}, sim::Engine::mujoco);
    const auto start = sim::render(world.state(), 96, 96);
    REQUIRE(start.side.size() == cv::Size(96, 96));
    REQUIRE(start.wrist.size() == cv::Size(96, 96));
    REQUIRE(start.side.type() == CV_8UC3);
    cv::Scalar mean;
    cv::Scalar spread;
    cv::meanStdDev(start.side, mean, spread);
    CHECK(spread[0] + spread[1] + spread[2] > 30.0);  // a scene, not a blank frame
    CHECK(cv::norm(start.side, start.wrist, cv::NORM_L1) > 96.0 * 96.0 * 3.0 * 10.0);

    // Equal scenes give equal pixels.
    const auto again = sim::render(world.state(), 96, 96);
    CHECK(cv::norm(start.side, again.side, cv::NORM_INF) == 0.0);

    auto expert = expert_for(24);
    for (int s = 0; s < 20; ++s) {
        world.step(expert.act(world.state()));
    }
    const auto later = sim::render(world.state(), 96, 96);
    CHECK(cv::norm(start.wrist, later.wrist, cv::NORM_L1) > 96.0 * 96.0 * 3.0 * 5.0);

    sim::SceneState dim = world.snapshot();
    dim.lighting.brightness *= 0.45;
    world.restore(dim);
    const auto darker = sim::render(world.state(), 96, 96);
    CHECK(mean_brightness(darker.side) < 0.8 * mean_brightness(later.side));

    // Worlds rendered in turn on one thread (robots in one process) each get their own pictures.
    sim::World other(sim::Task::pick_place, 25, {}, sim::Engine::mujoco);
    const auto first = sim::render(world.state(), 96, 96);
    const auto of_other = sim::render(other.state(), 96, 96);
    const auto first_again = sim::render(world.state(), 96, 96);
    CHECK(cv::norm(first.side, of_other.side, cv::NORM_L1) > 0.0);
    CHECK(cv::norm(first.side, first_again.side, cv::NORM_INF) == 0.0);
    CHECK(cv::norm(first.wrist, first_again.wrist, cv::NORM_INF) == 0.0);
}

TEST_CASE("MuJoCo world: the drawer opens by its handle only, on the mujoco engine only") {
    REQUIRE_THROWS_WITH(sim::World(sim::Task::drawer, 1, {}, sim::Engine::planar),
                        Catch::Contains("mujoco engine only"));

    sim::World world(sim::Task::drawer, 31, {}, sim::Engine::mujoco);
    REQUIRE(world.drawer_opening() == Approx(0.0).margin(1e-3));
    // Closing beside the handle and pulling catches nothing: the drawer stays shut.
    const auto handle = world.state().objects[0].position;
    const double side = handle.x() > 0.0 ? -0.12 : 0.12;  // the open fingers clear the handle
    const auto move_to = [&](const sim::Vec3& goal, double gripper, int steps) {
        for (int s = 0; s < steps; ++s) {
            sim::Vec3 delta = goal - world.state().ee;
            if (delta.norm() > 0.02) delta *= 0.02 / delta.norm();
            world.step({delta, gripper});
        }
    };
    move_to(sim::Vec3(handle.x() + side, handle.y(), 0.25), 0.0, 30);
    move_to(sim::Vec3(handle.x() + side, handle.y(), handle.z()), 0.0, 15);
    move_to(sim::Vec3(handle.x() + side, handle.y(), handle.z()), 1.0, 3);
    move_to(sim::Vec3(handle.x() + side, handle.y() - 0.15, handle.z()), 1.0, 12);
    CHECK(world.state().ee.y() < handle.y() - 0.1);  // the arm did pull back
    CHECK(world.drawer_opening() < 0.01);
    CHECK_FALSE(world.success());
    move_to(sim::Vec3(world.state().ee.x(), world.state().ee.y(), 0.25), 0.0, 10);

    // The expert grasps the handle and pulls: the drawer opens, by the physics.
    const int steps = run_expert(world, 31);
    REQUIRE(world.success());
    CHECK(world.drawer_opening() >= sim::World::drawer_open);
    CHECK(steps < sim::default_max_steps(sim::Task::drawer));
}

TEST_CASE("MuJoCo world: an injected slip drops the block, an injected knock-over topples it") {
    SECTION("slip") {
        sim::FailureOptions failures;
        failures.force = sim::FailureMode::slip;
        sim::World world(sim::Task::pick_place, 26, failures, sim::Engine::mujoco);
        auto expert = expert_for(26);
        int held_steps = 0;
        for (int s = 0; s < sim::default_max_steps(sim::Task::pick_place) && world.state().failure_step < 0; ++s) {
            world.step(expert.act(world.state()));
            held_steps += world.state().held == 0 ? 1 : 0;
        }
        REQUIRE(world.state().failure == sim::FailureMode::slip);
        CHECK(held_steps > 0);
        const double slipped_at = world.state().objects[0].position.z();
        for (int s = 0; s < 5; ++s) {
            world.step({sim::Vec3(0.0, 0.0, 0.02), 0.0});  // away from it, so nothing grasps it again
        }
        CHECK(world.state().held == -1);
        CHECK(world.state().objects[0].position.z() <= slipped_at + 1e-3);  // not carried up
        CHECK(world.state().objects[0].position.z() < 0.1);                 // it fell to the table
        CHECK_FALSE(world.success());
    }
    SECTION("knock-over") {
        sim::FailureOptions failures;
        failures.force = sim::FailureMode::knock_over;
        sim::World world(sim::Task::pick_place, 27, failures, sim::Engine::mujoco);
        auto expert = expert_for(27);
        for (int s = 0; s < sim::default_max_steps(sim::Task::pick_place) && world.state().failure_step < 0; ++s) {
            world.step(expert.act(world.state()));
        }
        REQUIRE(world.state().failure == sim::FailureMode::knock_over);
        for (int s = 0; s < 10; ++s) {
            world.step({sim::Vec3(0.0, 0.0, 0.02), 0.0});
        }
        CHECK_FALSE(world.state().objects[0].upright);
        CHECK(world.unrecoverable());
    }
}

TEST_CASE("MuJoCo world: failures the physics shows are labelled when they happen, whatever caused them") {
    SECTION("a block let go of in the air, away from the bin, is a drop") {
        sim::World world(sim::Task::pick_place, 26, {}, sim::Engine::mujoco);
        auto expert = expert_for(26);
        for (int s = 0; s < 160 && !(world.state().held == 0 && world.state().ee.z() > 0.15); ++s) {
            world.step(expert.act(world.state()));
        }
        REQUIRE(world.state().held == 0);
        CHECK(world.state().failure == sim::FailureMode::none);  // a clean grasp and lift
        const int let_go = world.state().step;
        world.step({sim::Vec3::Zero(), 0.0});
        CHECK(world.state().failure == sim::FailureMode::drop);
        CHECK(world.state().failure_step == let_go);
    }
    SECTION("driving the arm into the bin's wall is a collision") {
        sim::World world(sim::Task::pick_place, 3, {}, sim::Engine::mujoco);
        const sim::Vec3 bin = world.state().objects[1].position;
        // Down beside the bin, then straight through its wall at full speed.
        const sim::Vec3 beside = bin - sim::Vec3(0.0, 0.14, 0.0);
        for (int s = 0; s < 60 && (world.state().ee - sim::Vec3(beside.x(), beside.y(), 0.03)).norm() > 0.005; ++s) {
            world.step({sim::Vec3(beside.x(), beside.y(), 0.03) - world.state().ee, 1.0});
        }
        REQUIRE(world.state().failure == sim::FailureMode::none);
        for (int s = 0; s < 10 && world.state().failure == sim::FailureMode::none; ++s) {
            world.step({sim::Vec3(0.0, 0.025, 0.0), 1.0});
        }
        CHECK(world.state().failure == sim::FailureMode::collision);
    }
    SECTION("a jammed drawer holds against the pull: a stuck drawer; a free one opens with nothing labelled") {
        for (const std::uint32_t seed : {4U, 9U}) {
            INFO("seed " << seed);
            sim::FailureOptions jammed;
            jammed.force = sim::FailureMode::stuck_drawer;
            for (const bool jam : {true, false}) {
                sim::World world(sim::Task::drawer, seed, jam ? jammed : sim::FailureOptions{}, sim::Engine::mujoco);
                auto expert = expert_for(seed);
                for (int s = 0; s < 160 && !world.success(); ++s) {
                    world.step(expert.act(world.state()));
                }
                CHECK(world.success() == !jam);
                CHECK(world.state().failure == (jam ? sim::FailureMode::stuck_drawer : sim::FailureMode::none));
                CHECK((world.drawer_opening() < sim::World::drawer_open) == jam);
            }
        }
        // A person's scene reset frees the jam: the expert then opens the drawer from the start.
        sim::FailureOptions jammed_once;
        jammed_once.force = sim::FailureMode::stuck_drawer;
        sim::World world(sim::Task::drawer, 4, jammed_once, sim::Engine::mujoco);
        const sim::SceneState start = world.snapshot();
        auto expert = expert_for(4);
        for (int s = 0; s < 60; ++s) world.step(expert.act(world.state()));
        REQUIRE(world.state().failure == sim::FailureMode::stuck_drawer);
        world.reset_scene(start);
        CHECK(world.state().planned_failure == sim::FailureMode::none);
        auto again = expert_for(4);
        for (int s = 0; s < 160 && !world.success(); ++s) world.step(again.act(world.state()));
        CHECK(world.success());
        // Only the drawer task has a drawer to jam.
        sim::FailureOptions jammed;
        jammed.force = sim::FailureMode::stuck_drawer;
        CHECK(sim::World(sim::Task::push, 4, jammed, sim::Engine::mujoco).state().planned_failure ==
              sim::FailureMode::none);
    }
}

TEST_CASE(
    "MuJoCo world: a site config folder without scenes uses the shipped scene, and a broken scene is an error naming "
    "it") {
    const std::filesystem::path dir = armada::test::scratch_dir("mujoco_scene_errors");
    std::filesystem::create_directories(dir / "scenes");
    const ConfigDirOverride override_config(dir);
    const sim::World shipped(sim::Task::push, 1, {}, sim::Engine::mujoco);
    CHECK(shipped.state().physics.model != nullptr);

    std::ofstream(dir / "scenes" / "tabletop.xml") << "<mujoco><worldbody/></mujoco>\n";
    REQUIRE_THROWS_WITH(sim::World(sim::Task::push, 1, {}, sim::Engine::mujoco),
                        Catch::Contains("armada:objects") && Catch::Contains((dir / "scenes").string()));

    std::ofstream(dir / "scenes" / "tabletop.xml")
        << "<mujoco><worldbody><!-- armada:objects --></worldbody></mujoco>\n";
    REQUIRE_THROWS_WITH(sim::World(sim::Task::push, 1, {}, sim::Engine::mujoco),
                        Catch::Contains("has no <texture name=\"table_texture\">"));

    // The textures the episode redraws are there; the scene still does not compile.
    const std::string assets =
        "<asset><texture name=\"table_texture\" type=\"2d\" builtin=\"flat\" width=\"8\" height=\"8\"/>"
        "<material name=\"table\" texture=\"table_texture\"/>"
        "<texture name=\"floor_texture\" type=\"2d\" builtin=\"flat\" width=\"8\" height=\"8\"/>"
        "<material name=\"floor\" texture=\"floor_texture\"/></asset>";
    std::ofstream(dir / "scenes" / "tabletop.xml")
        << "<mujoco>" << assets << "<worldbody><!-- armada:objects --><geom type=\"bogus\"/></worldbody></mujoco>\n";
    REQUIRE_THROWS_WITH(sim::World(sim::Task::push, 1, {}, sim::Engine::mujoco),
                        Catch::Contains("could not compile") && Catch::Contains("bogus"));

    CHECK(sim::parse_engine("mujoco").value() == sim::Engine::mujoco);
    CHECK_FALSE(sim::parse_engine("bullet"));
    CHECK(sim::parse_engine("bullet").error().message ==
          "unknown simulation engine 'bullet' (expected planar or mujoco)");
}

TEST_CASE("MuJoCo's fatal errors are exceptions the caller reports, and a step that fails leaves the world as it was") {
    sim::World world(sim::Task::pick_place, 1, {}, sim::Engine::mujoco);
    auto expert = expert_for(1);
    // Up to the step where the expert closes the gripper: a step that changes more than the arm's pose.
    sim::Action action = expert.act(world.state());
    while (std::abs(action.gripper - world.state().gripper) < 0.5 && world.state().step < 60) {
        world.step(action);
        action = expert.act(world.state());
    }
    REQUIRE(std::abs(action.gripper - world.state().gripper) >= 0.5);
    const sim::SceneState before = world.snapshot();
    sim::World untouched = world;
    {
        const armada::test::OverflowMujocoStack overflow;  // inside the step, MuJoCo runs out of stack: its fatal error
        REQUIRE_THROWS_WITH(world.step(action), Catch::StartsWith("MuJoCo: "));
    }
    CHECK(world.state().step == before.step);
    CHECK(world.state().ee == before.ee);
    CHECK(world.state().gripper == before.gripper);
    CHECK(world.state().physics.state == before.physics.state);
    // The same step again, now that MuJoCo lets it through, is the step a world that never failed takes.
    world.step(action);
    untouched.step(action);
    CHECK(world.state().physics.state == untouched.state().physics.state);
    REQUIRE(run_expert(world, 1) < sim::default_max_steps(sim::Task::pick_place));
    CHECK(world.success());
}

TEST_CASE("MuJoCo world: an episode file records its engine and replays on it") {
    const sim::Encoder encoder;
    const auto record = sim::run_expert_episode(sim::Task::pick_place, 28, encoder, 12, sim::Engine::mujoco);
    const std::filesystem::path dir = armada::test::scratch_dir("mujoco_episode");
    const std::string path = (dir / "episode_0000.json").string();
    REQUIRE(sim::write_episode(record, path));
    const auto read = sim::read_episode(path);
    REQUIRE(read);
    CHECK(read->engine == sim::Engine::mujoco);
    const auto states = sim::replay(read.value());
    REQUIRE(states.size() == record.actions.size() + 1);
    CHECK(states.back().engine == sim::Engine::mujoco);
    // The replayed scene is the recorded one: the last embedding comes back exactly.
    CHECK(encoder.encode(sim::render(states.back()), states.back()) == record.embeddings.back());

    std::string text;
    {
        std::ifstream in(path);
        std::getline(in, text);
    }
    const std::string key = "\"engine\":\"mujoco\"";
    REQUIRE(text.find(key) != std::string::npos);
    text.replace(text.find(key), key.size(), "\"engine\":\"bullet\"");
    std::ofstream(path) << text << "\n";
    const auto refused = sim::read_episode(path);
    REQUIRE_FALSE(refused);
    CHECK_THAT(refused.error().message,
               Catch::Contains(path) && Catch::Contains("engine") && Catch::Contains("bullet"));
}
