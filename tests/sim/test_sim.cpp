// The simulated world on both engines: determinism under a seed,
// snapshot/restore, the cameras, every failure mode when forced, imitation and
// recovery; the planar world's own rules (a grasped object moves with the
// gripper, the encoder's stability under small changes). MuJoCo's own
// physics is in test_mujoco.cpp.

#include <catch2/catch.hpp>

#include <opencv2/core.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "armada/sim/episodes.hpp"
#include "process.hpp"

namespace {

namespace sim = armada::sim;

std::vector<sim::Demonstration> demonstrations(sim::Task task, int count, const sim::Encoder& encoder,
                                               sim::Engine engine) {
    std::vector<sim::Demonstration> demos;
    for (int n = 0; n < count; ++n) {
        const auto record = sim::run_expert_episode(task, 100 + static_cast<std::uint32_t>(n), encoder,
                                                    sim::default_max_steps(task), engine);
        if (record.success) {
            demos.push_back(record.demonstration);
        }
    }
    return demos;
}

double distance(const std::vector<float>& a, const std::vector<float>& b) {
    double sum = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) {
        const double d = static_cast<double>(a[k]) - static_cast<double>(b[k]);
        sum += d * d;
    }
    return std::sqrt(sum);
}

double norm(const std::vector<float>& a) {
    return distance(a, std::vector<float>(a.size(), 0.0F));
}

}  // namespace

TEST_CASE("the task list names every task") {
    CHECK(sim::task_names() == std::vector<std::string>{"pick_place", "push", "drawer"});
    CHECK(sim::parse_task("stack").error().message == "unknown task 'stack' (expected pick_place, push or drawer)");
}

const auto planar = sim::Engine::planar;

sim::Engine either_engine() {
    const auto engine = GENERATE(sim::Engine::planar, sim::Engine::mujoco);
    UNSCOPED_INFO("engine " << sim::engine_name(engine));
    return engine;
}

TEST_CASE("the scripted expert solves both tasks most of the time on the planar world") {
    const sim::Encoder encoder;
    for (const auto task : {sim::Task::pick_place, sim::Task::push}) {
        int successes = 0;
        for (int n = 0; n < 20; ++n) {
            successes += sim::run_expert_episode(task, 300 + static_cast<std::uint32_t>(n), encoder,
                                                 sim::default_max_steps(task), planar)
                                 .success
                             ? 1
                             : 0;
        }
        INFO(sim::task_name(task));
        CHECK(successes >= 17);
    }
}

TEST_CASE("episodes are deterministic under a seed, and differ between seeds") {
    const auto engine = either_engine();
    const sim::Encoder encoder;
    const auto a = sim::run_expert_episode(sim::Task::pick_place, 7, encoder, 160, engine);
    const auto b = sim::run_expert_episode(sim::Task::pick_place, 7, encoder, 160, engine);
    const auto c = sim::run_expert_episode(sim::Task::pick_place, 8, encoder, 160, engine);
    REQUIRE(a.steps() == b.steps());
    for (int t = 0; t < a.steps(); ++t) {
        REQUIRE(a.embeddings[static_cast<std::size_t>(t)] == b.embeddings[static_cast<std::size_t>(t)]);
    }
    CHECK(a.embeddings.front() != c.embeddings.front());
    // Replaying seed and actions reproduces the run.
    sim::World world(sim::Task::pick_place, 7, {}, engine);
    for (const auto& action : a.actions) {
        world.step(action);
    }
    CHECK(world.success() == a.success);
}

TEST_CASE("on the planar world objects never pass through the table, and a grasped object moves with the gripper") {
    const sim::Encoder encoder;
    for (const auto task : {sim::Task::pick_place, sim::Task::push}) {
        for (std::uint32_t seed = 0; seed < 10; ++seed) {
            const auto record = sim::run_expert_episode(task, seed, encoder, 160, planar);
            const auto states = sim::replay(record);
            for (const auto& state : states) {
                CHECK(state.ee.z() >= 0.01 - 1e-12);
                for (const auto& object : state.objects) {
                    if (object.position.z() < -0.1) {
                        continue;  // fell off the table's edge
                    }
                    const double rest = object.upright ? object.size.z() / 2 : object.size.x() / 2;
                    CHECK(object.position.z() >= rest - 1e-9);
                }
                if (state.held >= 0) {
                    const auto& held = state.objects[static_cast<std::size_t>(state.held)];
                    CHECK(std::hypot(held.position.x() - state.ee.x(), held.position.y() - state.ee.y()) < 1e-9);
                    CHECK(state.gripper >= 0.5);
                }
            }
        }
    }
}

TEST_CASE("a pick-and-place demonstration grasps, carries and releases the block into the bin") {
    const auto engine = either_engine();
    const sim::Encoder encoder;
    const auto record = sim::run_expert_episode(sim::Task::pick_place, 11, encoder, 160, engine);
    REQUIRE(record.success);
    const auto states = sim::replay(record);
    bool held = false;
    for (const auto& state : states) {
        held = held || state.held == 0;
    }
    CHECK(held);
    CHECK(states.back().held == -1);
}

TEST_CASE("restore puts the scene back exactly, and the same actions then give the same future") {
    const auto engine = either_engine();
    const auto task = GENERATE(sim::Task::push, sim::Task::pick_place);  // pick_place: restored mid-carry
    INFO(sim::task_name(task));
    sim::World world(task, 5, {}, engine);
    sim::ScriptedExpert expert({}, 5);
    for (int t = 0; t < 15; ++t) {
        world.step(expert.act(world.state()));
    }
    const auto snapshot = world.snapshot();
    std::vector<sim::Action> actions;
    for (int t = 0; t < 20; ++t) {
        actions.push_back(expert.act(world.state()));
        world.step(actions.back());
    }
    const auto after = world.snapshot();
    world.restore(snapshot);
    CHECK(world.state().step == 15);
    CHECK(world.state().ee == snapshot.ee);
    for (const auto& action : actions) {
        world.step(action);
    }
    CHECK(world.state().ee == after.ee);
    CHECK(world.state().objects[0].position == after.objects[0].position);
    CHECK(world.state().held == after.held);
    CHECK(world.state().gripped == after.gripped);
    CHECK(world.state().failure == after.failure);
}

TEST_CASE("the encoder is deterministic and stable: small scene changes move the embedding little") {
    // The planar world draws what the state says; MuJoCo draws its physics state.
    const sim::Encoder encoder(64);
    sim::World world(sim::Task::pick_place, 3, {}, planar);
    const auto base = world.state();
    const auto e1 = encoder.encode(sim::render(base), base);
    const auto e2 = encoder.encode(sim::render(base), base);
    CHECK(e1 == e2);
    CHECK(e1.size() == 64);
    auto nudged = base;
    nudged.ee.x() += 0.002;
    const auto e3 = encoder.encode(sim::render(nudged), nudged);
    auto moved = base;
    moved.ee += sim::Vec3(0.2, 0.15, -0.15);
    moved.objects[0].position.x() += 0.2;
    const auto e4 = encoder.encode(sim::render(moved), moved);
    CHECK(distance(e1, e3) < 0.1 * norm(e1));
    CHECK(distance(e1, e4) > 3.0 * distance(e1, e3));
    CHECK(sim::Encoder(32).encode(sim::render(base), base).size() == 32);
}

TEST_CASE("the cameras render both views at the requested size, lighting changing the pixels") {
    sim::World world(sim::Task::push, 4, {}, either_engine());
    auto state = world.state();
    const auto images = sim::render(state, 128, 128);
    CHECK(images.side.size() == cv::Size(128, 128));
    CHECK(images.wrist.size() == cv::Size(128, 128));
    state.lighting.brightness *= 0.5;
    const auto darker = sim::render(state, 128, 128);
    CHECK(cv::mean(darker.side)[0] < cv::mean(images.side)[0]);
}

TEST_CASE("every failure mode happens when forced, with its ground truth") {
    const auto engine = either_engine();
    const sim::Encoder encoder;
    sim::NearestNeighbourPolicy policy(demonstrations(sim::Task::pick_place, 20, encoder, engine), 9);
    for (const auto mode : {sim::FailureMode::slip, sim::FailureMode::knock_over, sim::FailureMode::stall,
                            sim::FailureMode::wrong_target}) {
        INFO(sim::failure_mode_name(mode));
        sim::FailureOptions options;
        options.force = mode;
        int seen = 0;
        for (std::uint32_t seed = 0; seed < 5; ++seed) {
            const auto record =
                sim::run_policy_episode(sim::Task::pick_place, 500 + seed, policy, options, encoder, 110, {}, engine);
            if (!record.success && record.failure == mode) {
                ++seen;
                CHECK(record.failure_step >= 0);
                CHECK(record.failure_step < record.steps());
            } else if (record.success && mode == sim::FailureMode::slip) {
                // A slip that left the block standing can be recovered: the drop
                // must still have happened (released while the gripper was told to hold).
                const auto states = sim::replay(record);
                for (std::size_t t = 1; t < states.size(); ++t) {
                    if (states[t - 1].held == 0 && states[t].held == -1 && record.actions[t - 1].gripper >= 0.5) {
                        ++seen;
                        break;
                    }
                }
            }
        }
        CHECK(seen >= 3);
    }
    // A lighting change is not a task failure; it changes what the cameras see.
    sim::FailureOptions lighting;
    lighting.force = sim::FailureMode::lighting_change;
    sim::World world(sim::Task::pick_place, 1, lighting, engine);
    const double before = world.state().lighting.brightness;
    for (int t = 0; t < 60; ++t) {
        world.step({});
    }
    CHECK(world.state().lighting.brightness < before);
}

TEST_CASE("the imitation policy succeeds on a fair share of rollouts, and chunks are stochastic") {
    const auto engine = either_engine();
    const sim::Encoder encoder;
    sim::NearestNeighbourPolicy policy(demonstrations(sim::Task::push, 20, encoder, engine), 4);
    int successes = 0;
    for (std::uint32_t seed = 0; seed < 20; ++seed) {
        successes +=
            sim::run_policy_episode(sim::Task::push, 900 + seed, policy, {}, encoder, 120, {}, engine).success ? 1 : 0;
    }
    // MuJoCo's puck slides and spins under contact: 6 of these 20 on it.
    CHECK(successes >= (engine == sim::Engine::mujoco ? 4 : 8));
    CHECK(successes <= 19);  // imitation is imperfect: FLOAT has failures to find
    sim::World world(sim::Task::push, 2, {}, engine);
    const auto a = policy.sample_chunk(world.state());
    const auto b = policy.sample_chunk(world.state());
    CHECK(a.size() == sim::NearestNeighbourPolicy::chunk_steps);
    CHECK(a.front().delta != b.front().delta);
}

TEST_CASE("sampling action batches for STAC leaves the executed rollout unchanged") {
    const auto engine = either_engine();
    const sim::Encoder encoder;
    auto demos = demonstrations(sim::Task::pick_place, 10, encoder, engine);
    sim::NearestNeighbourPolicy plain(demos, 4), sampled(demos, 4);
    const auto a = sim::run_policy_episode(sim::Task::pick_place, 77, plain, {}, encoder, 120, {}, engine);
    const auto b = sim::run_policy_episode(sim::Task::pick_place, 77, sampled, {}, encoder, 120, {8, 6}, engine);
    REQUIRE(a.actions.size() == b.actions.size());
    for (std::size_t t = 0; t < a.actions.size(); ++t) {
        CHECK(a.actions[t].delta == b.actions[t].delta);
    }
    CHECK(a.action_samples.empty());
    // One batch before every other step: 8 chunks x 6 actions x 4 values.
    CHECK(b.action_samples.size() == (b.actions.size() + 1) / 2);
    CHECK(b.action_samples.front().size() == 8 * 6 * 4);
    // The chunks of one batch differ: the policy is stochastic.
    CHECK(b.action_samples.front()[0] != b.action_samples.front()[6 * 4]);
}

TEST_CASE("episodes survive a write and a read, and bad episode files are named") {
    const auto engine = either_engine();
    const sim::Encoder encoder;
    const auto record = sim::run_expert_episode(sim::Task::push, 21, encoder, 160, engine);
    const std::string dir = ARMADA_TEST_OUTPUT_DIR "/sim-episode";
    std::filesystem::create_directories(dir);
    REQUIRE(sim::write_episode(record, dir + "/episode_0000.json").ok());
    auto back = sim::read_episode(dir + "/episode_0000.json");
    REQUIRE(back.ok());
    CHECK(back->actions.size() == record.actions.size());
    CHECK(back->demonstration.size() == record.demonstration.size());
    CHECK(back->success == record.success);
    CHECK(back->engine == engine);
    CHECK(sim::replay(back.value()).back().ee == sim::replay(record).back().ee);
    std::ofstream(dir + "/broken.json") << "{\"task\": \"push\"}";
    CHECK_THAT(sim::read_episode(dir + "/broken.json").error().message,
               Catch::StartsWith(dir + "/broken.json: malformed episode"));
}

TEST_CASE("the scripted recovery controller finishes the task from a scene a person disturbed, on the planar world") {
    for (const auto task : {sim::Task::pick_place, sim::Task::push}) {
        INFO(sim::task_name(task));
        int recovered = 0;
        for (std::uint32_t seed = 0; seed < 6; ++seed) {
            sim::World world(task, 700 + seed, {}, planar);
            sim::ScriptedExpert expert({}, seed);
            for (int t = 0; t < 25; ++t) {
                world.step(expert.act(world.state()));
            }
            // A person (or a bump) moves things: the object is dropped and displaced,
            // the arm thrown up and aside.
            auto disturbed = world.snapshot();
            disturbed.held = -1;
            disturbed.gripper = 0.0;
            auto& item = disturbed.objects[0];
            item.position.x() = std::clamp(item.position.x() + 0.12, -0.3, 0.3);
            item.position.y() = std::clamp(item.position.y() - 0.08, -0.2, 0.2);
            item.position.z() = item.size.z() / 2;
            disturbed.ee += sim::Vec3(-0.1, 0.1, 0.1);
            world.restore(disturbed);
            for (int t = 0; t < 200 && !world.success(); ++t) {
                world.step(expert.act(world.state()));
            }
            recovered += world.success() ? 1 : 0;
        }
        CHECK(recovered >= 5);
    }
}

TEST_CASE(
    "on MuJoCo the scripted recovery controller finishes the task after the object was dropped and the arm thrown "
    "aside") {
    for (const auto task : {sim::Task::pick_place, sim::Task::push}) {
        INFO(sim::task_name(task));
        int recovered = 0, disturbed = 0, standing = 0;
        for (std::uint32_t seed = 0; seed < 6; ++seed) {
            sim::World world(task, 700 + seed);
            sim::ScriptedExpert expert({}, seed);
            for (int t = 0; t < 25; ++t) {
                world.step(expert.act(world.state()));
            }
            // The physics disturbs it: the grip opens, whatever is held drops,
            // and the arm is pulled up and aside.
            const sim::Vec3 before = world.state().objects[0].position;
            for (int t = 0; t < 5; ++t) {
                world.step({sim::Vec3(-0.02, 0.02, 0.02), 0.0});
            }
            disturbed +=
                (world.state().objects[0].position - before).norm() > 0.005 || (world.state().ee - before).norm() > 0.1
                    ? 1
                    : 0;
            // A tall block dropped from the carry height may topple: only a scene reset undoes that.
            standing += world.unrecoverable() ? 0 : 1;
            for (int t = 0; t < 200 && !world.success() && !world.unrecoverable(); ++t) {
                world.step(expert.act(world.state()));
            }
            recovered += world.success() ? 1 : 0;
        }
        CHECK(disturbed == 6);
        CHECK(standing >= 3);
        CHECK(recovered == standing);
    }
}

TEST_CASE("a demonstrations folder yields its successful expert episodes, and only of one task") {
    const std::string dir = armada::test::scratch_dir("sim-demonstrations");
    std::filesystem::create_directories(dir + "/episodes");
    const sim::Encoder encoder(16);
    int successes = 0, samples = 0, longest = 0;
    for (std::uint32_t n = 0; n < 3; ++n) {
        const auto record =
            sim::run_expert_episode(sim::Task::push, 40 + n, encoder, sim::default_max_steps(sim::Task::push));
        if (record.success) {
            ++successes;
            samples += record.steps();
            longest = std::max(longest, record.steps());
        }
        REQUIRE(sim::write_episode(record, dir + "/episodes/episode_000" + std::to_string(n) + ".json").ok());
    }
    REQUIRE(successes > 0);
    // A policy rollout beside them is no demonstration.
    sim::NearestNeighbourPolicy policy(demonstrations(sim::Task::push, 2, encoder, sim::Engine::mujoco), 1);
    const auto rollout = sim::run_policy_episode(sim::Task::push, 9, policy, {}, encoder, 20);
    REQUIRE(sim::write_episode(rollout, dir + "/episodes/episode_0009.json").ok());

    auto set = sim::read_demonstrations(dir);
    REQUIRE(set.ok());
    CHECK(set->task == sim::Task::push);
    CHECK(set->engine == sim::Engine::mujoco);
    CHECK(static_cast<int>(set->demonstrations.size()) == successes);
    CHECK(set->samples == samples);
    CHECK(set->longest == longest);

    auto other_task = sim::read_demonstrations(dir, sim::Task::pick_place);
    REQUIRE(!other_task.ok());
    CHECK_THAT(other_task.error().message, Catch::Contains("holds push episodes, not only pick_place"));
    auto none = sim::read_demonstrations(dir + "/missing");
    REQUIRE(!none.ok());
    CHECK_THAT(none.error().message, Catch::Contains("has no episodes/ folder"));

    // Demonstrations of the other world beside them are refused, not mixed in.
    REQUIRE(sim::write_episode(sim::run_expert_episode(sim::Task::push, 40, encoder, 160, planar),
                               dir + "/episodes/episode_0010.json")
                .ok());
    auto mixed = sim::read_demonstrations(dir);
    REQUIRE(!mixed.ok());
    CHECK_THAT(mixed.error().message, Catch::Contains("holds episodes of both engines (mujoco and planar)"));
}
