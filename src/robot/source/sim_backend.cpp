#include "armada/robot/sim_backend.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "armada/policy/sim_policy.hpp"
#include "armada/sim/episodes.hpp"

namespace armada::robot {

namespace {

constexpr double held_object_weight_n = 0.98;  // 0.1 kg: what the wrist feels while carrying

}  // namespace

Result<std::unique_ptr<SimBackend>> SimBackend::create(const std::string& task,
                                                       const config::SimBackendSettings& settings, int camera_width,
                                                       int camera_height) {
    auto parsed = sim::parse_task(task);
    if (!parsed) {
        return Error{fmt::format("task: {}", parsed.error().message)};
    }
    try {
        return std::unique_ptr<SimBackend>(new SimBackend(parsed.value(), settings.engine, settings.seed,
                                                          settings.failures, camera_width, camera_height));
    } catch (const std::runtime_error& error) {  // the MuJoCo scene could not be built
        return Error{fmt::format("sim.engine {}: {}", sim::engine_name(settings.engine), error.what())};
    }
}

ArmState SimBackend::state() const {
    const auto& s = world_.state();
    ArmState arm;
    arm.position = s.ee;
    arm.rot6d = sim::rot6d_from_yaw(s.ee_yaw);
    arm.gripper = s.gripper;
    if (s.held >= 0) {
        arm.wrench[2] = -held_object_weight_n;
    }
    return arm;
}

ArmLimits SimBackend::limits() const {
    ArmLimits limits;
    const double half = sim::World::table_half_extent;
    limits.workspace_min = Vec3(-half, -half, 0.01);
    limits.workspace_max = Vec3(half, half, 0.5);
    limits.max_speed_mps = sim::World::max_speed;
    return limits;
}

Result<void> SimBackend::move(const MotionCommand& command) {
    if (!command.position.allFinite() || !std::isfinite(command.gripper)) {
        return Error{"sim backend: motion command with a non-finite value"};
    }
    try {
        world_.step({command.position - world_.state().ee, std::clamp(command.gripper, 0.0, 1.0)});
    } catch (const std::runtime_error& error) {  // MuJoCo failed inside the step
        return Error{fmt::format("sim backend: step {}: {}", world_.state().step, error.what())};
    }
    return success();
}

Result<CameraFrames> SimBackend::capture() {
    try {
        const auto images = sim::render(world_.state(), width_, height_);
        return CameraFrames{images.side, images.wrist};
    } catch (const std::runtime_error& error) {  // MuJoCo's renderer could not start or failed
        return Error{fmt::format("cameras: {}", error.what())};
    }
}

Result<void> SimBackend::start_episode(std::uint32_t episode) {
    episode_seed_ = base_seed_ + episode;
    try {
        world_ = sim::World(task_, episode_seed_, failures_, engine_);
    } catch (const std::runtime_error& error) {
        return Error{fmt::format("episode {} (seed {}): {}", episode, episode_seed_, error.what())};
    }
    snapshots_.assign(1, world_.snapshot());
    return success();
}

nlohmann::json SimBackend::ground_truth() const {
    const auto& s = world_.state();
    return {{"engine", sim::engine_name(engine_)},
            {"seed", episode_seed_},
            {"planned_failure", sim::failure_mode_name(s.planned_failure)},
            {"failure", sim::failure_mode_name(s.failure)},
            {"failure_step", s.failure_step >= 0 ? nlohmann::json(s.failure_step) : nlohmann::json(nullptr)}};
}

void SimBackend::mark_step(int step) {
    snapshots_.resize(static_cast<std::size_t>(std::max(step, 0)));
    snapshots_.push_back(world_.snapshot());
}

void SimBackend::scene_reset(int step) {
    if (step >= 0 && static_cast<std::size_t>(step) < snapshots_.size()) {
        // The injected failure struck once and the human's reset undid it (a jammed drawer freed).
        try {
            world_.reset_scene(snapshots_[static_cast<std::size_t>(step)]);
        } catch (const std::runtime_error& e) {
            spdlog::error("scene reset to step {}: {}", step, e.what());
            world_.restore(snapshots_[static_cast<std::size_t>(step)]);
        }
        snapshots_.resize(static_cast<std::size_t>(step) + 1);
    }
}

namespace {

Result<std::unique_ptr<sim::ImitationPolicy>> nearest_neighbour(const config::SimBackendSettings& settings,
                                                                sim::Task task) {
    auto demos = sim::read_demonstrations(settings.demos, task);
    if (!demos) {
        return Error{fmt::format("sim.demos: {}", demos.error().message)};
    }
    if (demos->engine != settings.engine) {
        spdlog::warn("sim.demos were recorded on the {} engine; the robot runs {} (sim.engine)",
                     sim::engine_name(demos->engine), sim::engine_name(settings.engine));
    }
    return std::unique_ptr<sim::ImitationPolicy>(
        std::make_unique<sim::NearestNeighbourPolicy>(std::move(demos->demonstrations), settings.seed));
}

Result<std::unique_ptr<sim::ImitationPolicy>> learned(const std::string& file,
                                                      const config::SimBackendSettings& settings, int camera_width,
                                                      int camera_height) {
    auto model = policy::VisuomotorPolicy::load(file);
    if (!model) {
        return Error{fmt::format("policy.file: {}", model.error().message)};
    }
    if (const auto trained_in = policy::trained_engine(*model); trained_in && *trained_in != settings.engine) {
        spdlog::warn("policy.file was trained on the {} engine; the robot runs {} (sim.engine)",
                     sim::engine_name(*trained_in), sim::engine_name(settings.engine));
    }
    policy::set_threads(1);  // one core for the policy; the node's other threads keep theirs
    policy::SimPolicyOptions options;
    options.camera_width = camera_width;
    options.camera_height = camera_height;
    return std::unique_ptr<sim::ImitationPolicy>(
        std::make_unique<policy::LearnedSimPolicy>(std::move(model).value(), settings.seed, options));
}

}  // namespace

Result<std::unique_ptr<SimPolicy>> SimPolicy::create(SimBackend& backend, const config::PolicySettings& policy_settings,
                                                     const config::SimBackendSettings& settings, int camera_width,
                                                     int camera_height) {
    auto policy = policy_settings.kind == config::PolicyKind::torchscript
                      ? learned(policy_settings.file, settings, camera_width, camera_height)
                      : nearest_neighbour(settings, backend.task());
    if (!policy) {
        return policy.error();
    }
    std::optional<sim::Encoder> encoder;
    if (settings.encoder.empty()) {
        encoder.emplace(settings.embedding_dim);
    } else {
        auto onnx = sim::Encoder::from_onnx(settings.encoder);
        if (!onnx) {
            return Error{fmt::format("sim.encoder: {}", onnx.error().message)};
        }
        encoder.emplace(std::move(onnx).value());
    }
    return std::unique_ptr<SimPolicy>(
        new SimPolicy(backend, std::move(policy).value(), std::move(*encoder), policy_settings.action_samples));
}

// The learned policy renders the scene to act; MuJoCo failing there must not
// take the node down: the step is a failed one (no samples, no counterfactual).
std::optional<ActionSamples> SimPolicy::sample_actions(const PolicyInput& /*input*/) {
    const sim::SceneState& state = backend_.world().state();
    if (action_samples_ < 2 || state.step % policy_->chunk() != 0) {
        return std::nullopt;
    }
    constexpr int horizon = 8;
    ActionSamples samples{{}, action_samples_, horizon, 4};
    try {
        for (const auto& chunk :
             policy_->sample_chunks(state, sim::policy_target(state), action_samples_, horizon, sampler_)) {
            for (const auto& a : chunk) {
                samples.values.insert(samples.values.end(),
                                      {static_cast<float>(a.delta.x()), static_cast<float>(a.delta.y()),
                                       static_cast<float>(a.delta.z()), static_cast<float>(a.gripper)});
            }
        }
    } catch (const std::runtime_error& error) {
        spdlog::error("sim policy: sampling chunks at step {}: {}", state.step, error.what());
        return std::nullopt;
    }
    return samples;
}

Result<MotionCommand> SimPolicy::act(const PolicyInput& /*input*/) {
    const sim::SceneState& state = backend_.world().state();
    try {
        const sim::Action action = sim::policy_action(backend_.world(), *policy_);
        return MotionCommand{state.ee + action.delta, action.gripper};
    } catch (const std::runtime_error& error) {
        return Error{fmt::format("sim policy: step {}: {}", state.step, error.what())};
    }
}

std::vector<float> SimPolicy::embed(const CameraFrames& frames, const ArmState& /*arm*/) {
    const sim::CameraImages images{frames.side, frames.wrist};
    auto latent = policy_->embed(images, backend_.world().state());
    return latent ? std::move(*latent) : encoder_.encode(images, backend_.world().state());
}

std::optional<bool> SimPolicy::would_succeed(int steps_left) {
    try {
        return sim::policy_would_succeed(backend_.world(), *policy_, steps_left);
    } catch (const std::runtime_error& error) {
        spdlog::error("sim policy: playing the episode out: {}", error.what());
        return std::nullopt;
    }
}

}  // namespace armada::robot
