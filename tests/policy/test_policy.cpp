// The learned visuomotor policy: a tiny model trained on a few scripted
// demonstrations (the ReplayBuffer `armada sim demos --zarr` writes) learns,
// saves and loads as TorchScript with its metadata, loads in Python, and
// drives the simulation.

#include <fmt/format.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "armada/policy/policy_cache.hpp"
#include "armada/policy/sim_policy.hpp"
#include "armada/policy/training.hpp"
#include "armada/sim/episodes.hpp"
#include "process.hpp"

using namespace armada;

namespace {

policy::PolicyShape tiny() {
    policy::PolicyShape s;
    s.embedding_dim = 16;
    s.horizon = 4;
    s.image_size = 16;
    s.channels = 8;
    s.hidden = 32;
    s.modes = 2;
    return s;
}

// Four pick-and-place demonstrations at 32 x 32 pixels, as a ReplayBuffer.
const zarr::ReplayBuffer& demonstrations() {
    static const zarr::ReplayBuffer buffer = [] {
        const sim::Encoder encoder(8);
        std::vector<sim::EpisodeRecord> records;
        for (std::uint32_t seed = 1; seed <= 4; ++seed) {
            records.push_back(sim::run_expert_episode(sim::Task::pick_place, seed, encoder, 160));
        }
        // One folder per test process: ctest runs this file's cases side by side.
        const std::string path = test::scratch_dir(fmt::format("policy-demos-{}", ::getpid())) + "/demos.zarr";
        auto written = sim::write_demonstrations_zarr(records, path, 32, 32);
        REQUIRE(written.ok());
        REQUIRE(*written == 4);
        auto read = zarr::read_replay_buffer(path);
        REQUIRE(read.ok());
        return std::move(read).value();
    }();
    return buffer;
}

policy::TrainingOptions quick(int epochs) {
    policy::TrainingOptions options;
    options.epochs = epochs;
    options.batch_size = 32;
    options.learning_rate = 3e-3;
    options.threads = 1;
    options.validation_share = 0.25;
    return options;
}

policy::Observation observation_of(const sim::SceneState& state) {
    const auto images = sim::render(state, 32, 32);
    return {images.side, images.wrist, policy::proprio_of(state)};
}

}  // namespace

TEST_CASE("the demonstrations' ReplayBuffer holds each step's scene and the expert's target") {
    const auto& data = demonstrations();
    REQUIRE(data.episode_count() == 4);
    CHECK(data.height == 32);
    CHECK(data.width == 32);
    // Row 0 of episode 0: the start pose; its action is that pose plus the expert's small step.
    const auto first = policy::step_action(data, 0);
    const double moved = std::hypot(first[0], first[1], first[2]);
    CHECK(moved > 0.0);
    CHECK(moved <= 0.03);
    CHECK(data.action_mode.front() == 0);  // HUMAN: demonstrations
}

TEST_CASE("training lowers the loss, and a held-out share is scored") {
    auto model = policy::VisuomotorPolicy::create(tiny(), policy::normalisation_of(demonstrations()), 3);
    REQUIRE(model.ok());
    int epochs_seen = 0;
    auto options = quick(6);
    options.progress = [&](int done, int total, double) {
        epochs_seen = done;
        CHECK(total == 6);
    };
    auto report = policy::train(*model, demonstrations(), options);
    REQUIRE(report.ok());
    CHECK(epochs_seen == 6);
    CHECK(report->final_loss < report->first_loss);
    CHECK(report->validation_rows > 0);
    CHECK(report->training_rows + report->validation_rows == demonstrations().rows);
    REQUIRE(report->validation_loss.has_value());
    CHECK(std::isfinite(*report->validation_loss));
}

TEST_CASE("a saved policy loads with the same outputs and its metadata, and fine-tunes from there") {
    auto model = policy::VisuomotorPolicy::create(tiny(), policy::normalisation_of(demonstrations()), 5);
    REQUIRE(model.ok());
    REQUIRE(policy::train(*model, demonstrations(), quick(2)).ok());
    model->set_metadata({{"task", "pick_place"}, {"version", "v7"}});
    const std::string path = test::scratch_dir("policy-save") + "/policy.pt";
    REQUIRE(model->save(path).ok());

    auto loaded = policy::VisuomotorPolicy::load(path);
    REQUIRE(loaded.ok());
    CHECK(loaded->shape().embedding_dim == 16);
    CHECK(loaded->shape().horizon == 4);
    CHECK(loaded->metadata().value("version", "") == "v7");
    const sim::World world(sim::Task::pick_place, 11);
    const auto o = observation_of(world.state());
    const auto a = model->encode(o), b = loaded->encode(o);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    REQUIRE(a->size() == 16);
    for (std::size_t k = 0; k < a->size(); ++k) CHECK((*b)[k] == Approx((*a)[k]).margin(1e-5));
    auto mixture = loaded->decode(*b);
    REQUIRE(mixture.ok());
    REQUIRE(mixture->weights.size() == 2);
    CHECK(mixture->weights[0] + mixture->weights[1] == Approx(1.0));
    CHECK(mixture->means[0].size() == 4);

    // Fine-tuning changes the copy's weights, never the parent's.
    auto child = loaded->clone();
    REQUIRE(policy::train(child, demonstrations(), quick(1)).ok());
    const auto after_parent = loaded->encode(o), after_child = child.encode(o);
    REQUIRE(after_parent.ok());
    REQUIRE(after_child.ok());
    CHECK((*after_parent)[0] == Approx((*b)[0]).margin(1e-6));
    double moved = 0.0;
    for (std::size_t k = 0; k < after_child->size(); ++k)
        moved += static_cast<double>(std::abs((*after_child)[k] - (*b)[k]));
    CHECK(moved > 1e-4);
}

TEST_CASE("python3-torch loads the TorchScript file and runs its contract") {
    auto model = policy::VisuomotorPolicy::create(tiny(), policy::normalisation_of(demonstrations()), 7);
    REQUIRE(model.ok());
    model->set_metadata({{"task", "push"}});
    const std::string dir = test::scratch_dir("policy-python");
    REQUIRE(model->save(dir + "/policy.pt").ok());
    const std::string script = dir + "/check.py";
    std::ofstream(script) << "import json, sys, torch\n"
                             "extra = {'armada.json': ''}\n"
                             "m = torch.jit.load(sys.argv[1], _extra_files=extra)\n"
                             "assert json.loads(extra['armada.json'])['task'] == 'push'\n"
                             "side = torch.zeros(2, 32, 32, 3, dtype=torch.uint8)\n"
                             "p = torch.zeros(2, 10)\n"
                             "z = m.encode(side, side, p)\n"
                             "assert tuple(z.shape) == (2, m.embedding_dim), z.shape\n"
                             "assert tuple(m.forward(side, side, p).shape) == (2, m.horizon, 4)\n"
                             "assert tuple(m.sample(z, 5).shape) == (2, 5, m.horizon, 4)\n"
                             "print('ok')\n";
    const auto checked =
        test::run_program(ARMADA_DEBIAN_PYTHON, {script, dir + "/policy.pt"}, std::chrono::seconds(120));
    INFO(checked.out << checked.err);
    CHECK(checked.exit_code == 0);
    CHECK_THAT(checked.out, Catch::Contains("ok"));
}

TEST_CASE("a file that is not an armada policy is refused with the reason") {
    const std::string dir = test::scratch_dir("policy-bad");
    std::ofstream(dir + "/garbage.pt") << "not a zip archive";
    auto garbage = policy::VisuomotorPolicy::load(dir + "/garbage.pt");
    REQUIRE_FALSE(garbage.ok());
    CHECK_THAT(garbage.error().message, Catch::Contains("garbage.pt"));
    auto missing = policy::VisuomotorPolicy::load(dir + "/missing.pt");
    REQUIRE_FALSE(missing.ok());
    CHECK_THAT(missing.error().message, Catch::Contains("no such policy file"));
    policy::PolicyShape wrong = tiny();
    wrong.embedding_dim = 2;
    auto refused = policy::VisuomotorPolicy::create(wrong, {}, 1);
    REQUIRE_FALSE(refused.ok());
    CHECK_THAT(refused.error().message, Catch::Contains("embedding_dim"));
}

TEST_CASE("the learned policy drives the simulation from its cameras and embeds with its latent") {
    auto model = policy::VisuomotorPolicy::create(tiny(), policy::normalisation_of(demonstrations()), 9);
    REQUIRE(model.ok());
    REQUIRE(policy::train(*model, demonstrations(), quick(2)).ok());
    policy::SimPolicyOptions options;
    options.camera_width = 32;
    options.camera_height = 32;
    policy::LearnedSimPolicy learned(std::move(model).value(), 4, options);
    CHECK(learned.chunk() == 2);
    const sim::Encoder unused(8);
    const auto record = sim::run_policy_episode(sim::Task::pick_place, 31, learned, {}, unused, 12, {3, 4});
    REQUIRE(record.steps() == 12);
    REQUIRE(record.embeddings.size() == 12);
    CHECK(record.embeddings.front().size() == 16);  // the policy's latent, not the 8-d encoder's
    for (const auto& a : record.actions) {
        CHECK(a.delta.allFinite());
        CHECK(a.gripper >= 0.0);
        CHECK(a.gripper <= 1.0);
    }
    CHECK(record.sampling.every == 2);
    REQUIRE(record.action_samples.size() == 6);
    CHECK(record.action_samples.front().size() == 3 * 4 * 4);

    // Its embedding is the model's latent of the rendered scene and proprioception.
    sim::World world(sim::Task::pick_place, 31);
    const auto images = sim::render(world.state(), 32, 32);
    const auto direct = learned.model().encode({images.side, images.wrist, policy::proprio_of(world.state())});
    REQUIRE(direct.ok());
    CHECK(*learned.embed(images, world.state()) == *direct);
}

TEST_CASE("a copy of a sampling learned policy draws what the original draws, and reseeding replays it") {
    auto model = policy::VisuomotorPolicy::create(tiny(), policy::normalisation_of(demonstrations()), 11);
    REQUIRE(model.ok());
    policy::SimPolicyOptions options;
    options.camera_width = options.camera_height = 32;
    options.temperature = 1.0;  // draws a mode and adds spread: the generator matters
    policy::LearnedSimPolicy learned(std::move(model).value(), 4, options);
    const auto run = [](sim::ImitationPolicy& p, int steps) {
        sim::World world(sim::Task::pick_place, 31);
        std::vector<sim::Action> actions;
        for (int t = 0; t < steps; ++t) {
            actions.push_back(p.act(world.state()));
            world.step(actions.back());
        }
        return actions;
    };
    learned.reseed(2);
    auto copy = learned.clone();
    const auto a = run(learned, 6), b = run(*copy, 6);
    learned.reseed(2);
    const auto c = run(learned, 6);
    learned.reseed(3);
    const auto d = run(learned, 6);
    bool differs = false;
    for (std::size_t t = 0; t < a.size(); ++t) {
        CHECK(a[t].delta.isApprox(b[t].delta));
        CHECK(a[t].delta.isApprox(c[t].delta));
        differs = differs || !a[t].delta.isApprox(d[t].delta);
    }
    CHECK(differs);  // another seed draws other chunks
}

TEST_CASE("a policy is trained once per request and then loaded from the cache") {
    const sim::Encoder encoder(8);
    policy::PolicyRequest request;
    request.task = "pick_place";
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
        request.demonstrations.push_back(sim::run_expert_episode(sim::Task::pick_place, seed, encoder, 160));
    }
    request.shape = tiny();
    request.training = quick(1);
    request.camera_width = request.camera_height = 32;
    request.cache_dir = test::scratch_dir("policy-cache");
    auto first = policy::cached_policy(request);
    REQUIRE(first.ok());
    CHECK(first->trained_now);
    auto again = policy::cached_policy(request);
    REQUIRE(again.ok());
    CHECK_FALSE(again->trained_now);
    CHECK(again->path == first->path);
    CHECK(again->policy.metadata().value("task", "") == "pick_place");

    // Other demonstrations are another policy; a damaged entry is trained again.
    request.demonstrations.pop_back();
    auto other = policy::cached_policy(request);
    REQUIRE(other.ok());
    CHECK(other->trained_now);
    CHECK(other->path != first->path);
    std::ofstream(other->path, std::ios::trunc) << "damaged";
    auto repaired = policy::cached_policy(request);
    REQUIRE(repaired.ok());
    CHECK(repaired->trained_now);

    // The library re-embedded by the policy: one latent per step of the demonstration.
    const auto latents = policy::embed_steps(first->policy, request.demonstrations.front(), 32, 32);
    REQUIRE(latents.ok());
    CHECK(latents->size() == static_cast<std::size_t>(request.demonstrations.front().steps()));
    CHECK(latents->front().size() == 16);
}
