#pragma once

// The learned visuomotor policy driving the simulation: it sees the scene
// only as its two cameras render it plus the arm's proprioception (no object
// positions), executes the first chunk() steps of each chunk it draws, and
// embeds with its own latent. A wrong-target failure makes it mistake the
// distractor for the object: it sees the two swapped.

#include <cstdint>
#include <memory>
#include <optional>

#include "armada/policy/visuomotor_policy.hpp"
#include "armada/sim/controllers.hpp"

namespace armada::policy {

struct SimPolicyOptions {
    int camera_width = 96;
    int camera_height = 96;
    int execute_steps = 2;  // of each drawn chunk (Ta)
    // 0: execute the heaviest mode's mean; above: a mode drawn by weight, plus this x its spread.
    double temperature = 0.0;
};

class LearnedSimPolicy final : public sim::ImitationPolicy {
public:
    LearnedSimPolicy(VisuomotorPolicy model, std::uint32_t seed, SimPolicyOptions options = {});

    std::string kind() const override { return "torchscript"; }
    int chunk() const override { return options_.execute_steps; }
    void reset() override { queued_.clear(); }
    void reseed(std::uint32_t seed) override {
        rng_.seed(seed);
        queued_.clear();
    }
    sim::Action act(const sim::SceneState& state, int target = 0) override;
    std::vector<std::vector<sim::Action>> sample_chunks(const sim::SceneState& state, int target, int count,
                                                        int horizon, std::mt19937& rng) const override;
    std::optional<std::vector<float>> embed(const sim::CameraImages& images,
                                            const sim::SceneState& state) const override;
    std::unique_ptr<sim::ImitationPolicy> clone() const override { return std::make_unique<LearnedSimPolicy>(*this); }

    const VisuomotorPolicy& model() const { return model_; }

private:
    // The mixture for the scene as the policy sees it going for `target`.
    ChunkMixture mixture(const sim::SceneState& state, int target) const;
    std::vector<float> latent(const Observation& observation) const;

    VisuomotorPolicy model_;
    SimPolicyOptions options_;
    std::mt19937 rng_;
    std::vector<sim::Action> queued_;  // reversed: the next action last
    // The last observation's latent: the node embeds what it then acts on.
    mutable std::uint64_t cached_key_ = 0;
    mutable std::vector<float> cached_latent_;
};

// Proprioception as the model reads it: tcp xyz, rot6d, gripper.
std::array<float, proprio_size> proprio_of(const sim::SceneState& state);

// The simulation engine the policy's training data came from (its metadata's
// "engine"); nullopt when it names none or one this build does not know.
std::optional<sim::Engine> trained_engine(const VisuomotorPolicy& model);

}  // namespace armada::policy
