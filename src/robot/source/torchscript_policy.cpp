#include "armada/robot/torchscript_policy.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "armada/policy/visuomotor_policy.hpp"

namespace armada::robot {

namespace {

policy::Observation observation_of(const CameraFrames& frames, const ArmState& arm) {
    policy::Observation o{frames.side, frames.wrist, {}};
    o.proprio[0] = static_cast<float>(arm.position.x());
    o.proprio[1] = static_cast<float>(arm.position.y());
    o.proprio[2] = static_cast<float>(arm.position.z());
    for (std::size_t k = 0; k < 6; ++k) o.proprio[3 + k] = static_cast<float>(arm.rot6d[k]);
    o.proprio[9] = static_cast<float>(arm.gripper);
    return o;
}

}  // namespace

Result<std::unique_ptr<TorchscriptPolicy>> TorchscriptPolicy::create(const config::PolicySettings& settings,
                                                                     std::uint32_t seed) {
    auto model = policy::VisuomotorPolicy::load(settings.file);
    if (!model) {
        return Error{fmt::format("policy.file: {}", model.error().message)};
    }
    policy::set_threads(1);  // one core for the policy; the node's other threads keep theirs
    return std::unique_ptr<TorchscriptPolicy>(new TorchscriptPolicy(
        std::make_unique<policy::VisuomotorPolicy>(std::move(model).value()), settings.action_samples, seed));
}

TorchscriptPolicy::TorchscriptPolicy(std::unique_ptr<policy::VisuomotorPolicy> model, int action_samples,
                                     std::uint32_t seed)
    : model_(std::move(model)), action_samples_(action_samples), seed_(seed), sampler_(seed) {}

TorchscriptPolicy::~TorchscriptPolicy() = default;

Result<void> TorchscriptPolicy::start_episode(std::uint32_t episode) {
    queued_displacements_.clear();
    queued_for_ = {0, -1};
    sampler_.seed(seed_ ^ (episode * 0x9e3779b9U));
    return success();
}

Result<MotionCommand> TorchscriptPolicy::act(const PolicyInput& input) {
    if (queued_displacements_.empty() || queued_for_ != std::pair(input.segment, input.step)) {
        // A new chunk every execute_steps, and after anything but the last step it planned (a rewind, a takeover).
        queued_displacements_.clear();
        if (input.frames == nullptr) {
            return Error{fmt::format("torchscript policy: no camera views at step {}", input.step)};
        }
        auto mixture = mixture_of(*input.frames, input.arm);
        if (!mixture) return mixture.error();
        const policy::ActionChunk& chunk = (*mixture)->most_likely();
        const int steps = std::min<int>(execute_steps, static_cast<int>(chunk.size()));
        for (int t = steps - 1; t >= 0; --t) {
            const auto& a = chunk[static_cast<std::size_t>(t)];
            queued_displacements_.push_back({Vec3(a[0], a[1], a[2]), std::clamp(static_cast<double>(a[3]), 0.0, 1.0)});
        }
    }
    const MotionCommand next = queued_displacements_.back();
    queued_displacements_.pop_back();
    queued_for_ = {input.segment, input.step + 1};
    return MotionCommand{input.arm.position + next.position, next.gripper};
}

std::optional<ActionSamples> TorchscriptPolicy::sample_actions(const PolicyInput& input) {
    if (action_samples_ < 2 || input.frames == nullptr || input.step % execute_steps != 0) {
        return std::nullopt;
    }
    auto mixture = mixture_of(*input.frames, input.arm);
    if (!mixture) return std::nullopt;
    ActionSamples samples{{}, action_samples_, sample_horizon, policy::action_size};
    for (int n = 0; n < action_samples_; ++n) {
        const policy::ActionChunk drawn = (*mixture)->sample(sampler_, 1.0);
        for (int t = 0; t < sample_horizon; ++t) {
            // Past the model's horizon the arm holds still.
            const bool inside = t < static_cast<int>(drawn.size());
            const policy::StepAction a =
                inside ? drawn[static_cast<std::size_t>(t)] : policy::StepAction{0, 0, 0, drawn.back()[3]};
            samples.values.insert(samples.values.end(), a.begin(), a.end());
        }
    }
    return samples;
}

std::vector<float> TorchscriptPolicy::embed(const CameraFrames& frames, const ArmState& arm) {
    auto latent = latent_of(frames, arm);
    return latent ? std::move(latent).value() : std::vector<float>{};
}

Result<std::vector<float>> TorchscriptPolicy::latent_of(const CameraFrames& frames, const ArmState& arm) {
    const CacheKey key{frames.side, frames.wrist, arm.position, arm.gripper};
    if (cached_ && cached_->key.same(key)) {
        return cached_->latent;
    }
    auto latent = model_->encode(observation_of(frames, arm));
    if (!latent) return latent.error();
    cached_ = Cached{key, *latent, nullptr};
    return std::move(latent).value();
}

Result<const policy::ChunkMixture*> TorchscriptPolicy::mixture_of(const CameraFrames& frames, const ArmState& arm) {
    auto latent = latent_of(frames, arm);
    if (!latent) return latent.error();
    if (!cached_->mixture) {
        auto mixture = model_->decode(*latent);
        if (!mixture) return mixture.error();
        cached_->mixture = std::make_shared<const policy::ChunkMixture>(std::move(mixture).value());
    }
    return cached_->mixture.get();
}

}  // namespace armada::robot
