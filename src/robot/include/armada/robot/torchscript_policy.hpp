#pragma once

// Robot policy "torchscript" on a backend other than the simulation: the
// learned visuomotor policy of policy.file (armada policy train, or a file a
// Python training script wrote following docs/policy.md) acting on the
// backend's two camera frames and the arm's pose. It executes the first
// execute_steps actions of the heaviest mode's chunk, embeds with its own
// latent, and samples chunks from its mixture for STAC.

#include <memory>
#include <random>

#include "armada/config/robot_config.hpp"
#include "armada/robot/policy.hpp"

namespace armada::policy {
class VisuomotorPolicy;
struct ChunkMixture;
}  // namespace armada::policy

namespace armada::robot {

class TorchscriptPolicy final : public Policy {
public:
    static Result<std::unique_ptr<TorchscriptPolicy>> create(const config::PolicySettings& settings,
                                                             std::uint32_t seed);
    ~TorchscriptPolicy() override;

    Result<void> start_episode(std::uint32_t episode) override;
    Result<MotionCommand> act(const PolicyInput& input) override;
    std::optional<ActionSamples> sample_actions(const PolicyInput& input) override;
    std::vector<float> embed(const CameraFrames& frames, const ArmState& arm) override;

    static constexpr int execute_steps = 2;  // Ta, as the simulation's learned policy
    static constexpr int sample_horizon = 8;

private:
    TorchscriptPolicy(std::unique_ptr<policy::VisuomotorPolicy> model, int action_samples, std::uint32_t seed);
    // The step's latent and the head's mixture for it, each computed once per
    // step's views: the node embeds, samples and acts on the same ones.
    Result<std::vector<float>> latent_of(const CameraFrames& frames, const ArmState& arm);
    Result<const policy::ChunkMixture*> mixture_of(const CameraFrames& frames, const ArmState& arm);

    struct CacheKey {
        cv::Mat side, wrist;  // held: their pixels cannot be freed and reused while cached
        Vec3 position = Vec3::Zero();
        double gripper = 0.0;
        bool same(const CacheKey& o) const {
            return side.data == o.side.data && wrist.data == o.wrist.data && position == o.position &&
                   gripper == o.gripper;
        }
    };
    struct Cached {
        CacheKey key;
        std::vector<float> latent;
        std::shared_ptr<const policy::ChunkMixture> mixture;  // decoded when first asked for
    };
    std::optional<Cached> cached_;

    std::unique_ptr<policy::VisuomotorPolicy> model_;
    int action_samples_;
    std::uint32_t seed_;
    std::mt19937 sampler_;
    std::vector<MotionCommand> queued_displacements_;  // reversed: the next one last; position is a displacement
    std::pair<std::uint32_t, int> queued_for_{0, -1};  // segment and step the queue's next action is for
};

}  // namespace armada::robot
