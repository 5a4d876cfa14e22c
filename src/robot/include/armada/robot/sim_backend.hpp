#pragma once

// The simulation behind RobotBackend: the tabletop world of armada::sim with
// its cameras, and the policy that drives it: the learned visuomotor policy
// (TorchScript, embedding with its own latent) or nearest-neighbour cloning
// with the random-feature (or ONNX) encoder. One World step per control period.

#include <memory>
#include <string>
#include <vector>

#include <armada/msg/sim.h>

#include "armada/config/robot_config.hpp"
#include "armada/robot/policy.hpp"
#include "armada/sim/camera.hpp"
#include "armada/sim/controllers.hpp"
#include "armada/sim/world.hpp"

namespace armada::robot {

class SimBackend final : public RobotBackend {
public:
    // Checks the task name.
    static Result<std::unique_ptr<SimBackend>> create(const std::string& task,
                                                      const config::SimBackendSettings& settings, int camera_width,
                                                      int camera_height);

    std::string name() const override { return "sim"; }
    ArmState state() const override;
    ArmLimits limits() const override;
    std::optional<double> step_duration_s() const override { return sim::World::dt; }
    Result<void> move(const MotionCommand& command) override;
    Result<CameraFrames> capture() override;
    Result<void> start_episode(std::uint32_t episode) override;
    void mark_step(int step) override;
    void scene_reset(int step) override;
    std::optional<bool> task_done() const override { return world_.success(); }
    sim::Task task() const { return task_; }
    nlohmann::json ground_truth() const override;
    std::vector<double> scene_features() const override { return sim::policy_features(world_.state()); }

    sim::World& world() { return world_; }
    const sim::World& world() const { return world_; }
    std::uint32_t episode_seed() const { return episode_seed_; }

private:
    SimBackend(sim::Task task, sim::Engine engine, std::uint32_t seed, sim::FailureOptions failures, int camera_width,
               int camera_height)
        : task_(task),
          engine_(engine),
          base_seed_(seed),
          failures_(failures),
          width_(camera_width),
          height_(camera_height),
          world_(task, seed, failures, engine) {}

    sim::Task task_;
    sim::Engine engine_;
    std::uint32_t base_seed_;
    std::uint32_t episode_seed_ = 0;
    sim::FailureOptions failures_;
    int width_;
    int height_;
    sim::World world_;
    std::vector<sim::SceneState> snapshots_;  // [t]: the scene after episode step t
};

class SimPolicy final : public Policy {
public:
    // policy.kind torchscript: loads policy.file; nearest_neighbour: reads the
    // demonstrations of sim.demos (from `armada sim demos`).
    static Result<std::unique_ptr<SimPolicy>> create(SimBackend& backend, const config::PolicySettings& policy,
                                                     const config::SimBackendSettings& settings, int camera_width,
                                                     int camera_height);

    // The sampling noise follows the episode's seed: an episode depends on its own seed only.
    Result<void> start_episode(std::uint32_t /*episode*/) override {
        policy_->reseed(backend_.episode_seed());
        sampler_.seed(backend_.episode_seed() ^ 0x5bac5bacU);
        return success();
    }
    Result<MotionCommand> act(const PolicyInput& input) override;
    std::optional<ActionSamples> sample_actions(const PolicyInput& input) override;
    std::vector<float> embed(const CameraFrames& frames, const ArmState& arm) override;
    std::optional<bool> would_succeed(int steps_left) override;

private:
    SimPolicy(SimBackend& backend, std::unique_ptr<sim::ImitationPolicy> policy, sim::Encoder encoder,
              int action_samples)
        : backend_(backend),
          policy_(std::move(policy)),
          encoder_(std::move(encoder)),
          action_samples_(action_samples) {}

    SimBackend& backend_;
    std::unique_ptr<sim::ImitationPolicy> policy_;
    sim::Encoder encoder_;  // stands in where the policy has no latent of its own
    int action_samples_;    // chunks per published batch; 0: none
    std::mt19937 sampler_;  // the batches' own draws: the executed rollout does not change
};

}  // namespace armada::robot
