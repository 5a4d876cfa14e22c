#include "armada/policy/sim_policy.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <utility>

#include "fingerprint.hpp"

namespace armada::policy {

namespace {

// Equal observations, equal keys.
std::uint64_t key_of(const Observation& o) {
    Fingerprint f;
    f.add(o.side);
    f.add(o.wrist);
    f.add(o.proprio);
    return f.value();
}

sim::Action to_action(const StepAction& a) {
    return {sim::Vec3(a[0], a[1], a[2]), std::clamp(static_cast<double>(a[3]), 0.0, 1.0)};
}

// The scene as a policy that mistakes object `target` for object 0 sees it.
sim::SceneState as_seen(const sim::SceneState& state, int target) {
    if (target == 0 || target >= static_cast<int>(state.objects.size())) {
        return state;
    }
    sim::SceneState seen = state;
    std::swap(seen.objects[0], seen.objects[static_cast<std::size_t>(target)]);
    if (seen.held == 0 || seen.held == target) {
        seen.held = seen.held == 0 ? target : 0;
    }
    return seen;
}

}  // namespace

std::array<float, proprio_size> proprio_of(const sim::SceneState& state) {
    std::array<float, proprio_size> p{};
    p[0] = static_cast<float>(state.ee.x());
    p[1] = static_cast<float>(state.ee.y());
    p[2] = static_cast<float>(state.ee.z());
    const auto rot6d = sim::rot6d_from_yaw(state.ee_yaw);
    for (std::size_t k = 0; k < 6; ++k) p[3 + k] = static_cast<float>(rot6d[k]);
    p[9] = static_cast<float>(state.gripper);
    return p;
}

LearnedSimPolicy::LearnedSimPolicy(VisuomotorPolicy model, std::uint32_t seed, SimPolicyOptions options)
    : model_(std::move(model)), options_(options), rng_(seed) {
    options_.execute_steps = std::clamp(options_.execute_steps, 1, model_.shape().horizon);
}

std::vector<float> LearnedSimPolicy::latent(const Observation& observation) const {
    const std::uint64_t key = key_of(observation);
    if (key != cached_key_ || cached_latent_.empty()) {
        auto encoded = model_.encode(observation);
        if (!encoded) {
            spdlog::error("learned policy: {}", encoded.error().message);
            return std::vector<float>(static_cast<std::size_t>(model_.shape().embedding_dim), 0.0F);
        }
        cached_latent_ = std::move(encoded).value();
        cached_key_ = key;
    }
    return cached_latent_;
}

ChunkMixture LearnedSimPolicy::mixture(const sim::SceneState& state, int target) const {
    const sim::SceneState seen = as_seen(state, target);
    const auto images = sim::render(seen, options_.camera_width, options_.camera_height);
    auto decoded = model_.decode(latent({images.side, images.wrist, proprio_of(seen)}));
    if (!decoded) {
        spdlog::error("learned policy: {}", decoded.error().message);
        ChunkMixture still;
        still.weights = {1.0};
        still.means = {ActionChunk(static_cast<std::size_t>(model_.shape().horizon), StepAction{0, 0, 0, 0})};
        still.stds = still.means;
        return still;
    }
    return std::move(decoded).value();
}

sim::Action LearnedSimPolicy::act(const sim::SceneState& state, int target) {
    if (queued_.empty()) {
        const ChunkMixture m = mixture(state, target);
        const ActionChunk chunk = options_.temperature > 0.0 ? m.sample(rng_, options_.temperature) : m.most_likely();
        for (int t = options_.execute_steps - 1; t >= 0; --t) {
            queued_.push_back(to_action(chunk[static_cast<std::size_t>(t)]));
        }
    }
    const sim::Action next = queued_.back();
    queued_.pop_back();
    return next;
}

std::vector<std::vector<sim::Action>> LearnedSimPolicy::sample_chunks(const sim::SceneState& state, int target,
                                                                      int count, int horizon, std::mt19937& rng) const {
    const ChunkMixture m = mixture(state, target);
    std::vector<std::vector<sim::Action>> chunks;
    for (int n = 0; n < count; ++n) {
        const ActionChunk drawn = m.sample(rng, 1.0);
        std::vector<sim::Action> chunk;
        for (int t = 0; t < horizon; ++t) {
            // Past the model's horizon the arm holds still.
            chunk.push_back(t < static_cast<int>(drawn.size()) ? to_action(drawn[static_cast<std::size_t>(t)])
                                                               : sim::Action{sim::Vec3::Zero(), chunk.back().gripper});
        }
        chunks.push_back(std::move(chunk));
    }
    return chunks;
}

std::optional<std::vector<float>> LearnedSimPolicy::embed(const sim::CameraImages& images,
                                                          const sim::SceneState& state) const {
    return latent({images.side, images.wrist, proprio_of(state)});
}

std::optional<sim::Engine> trained_engine(const VisuomotorPolicy& model) {
    const auto& metadata = model.metadata();
    if (!metadata.is_object() || !metadata.contains("engine") || !metadata["engine"].is_string()) return std::nullopt;
    return parse_choice(sim::engines, metadata["engine"].get<std::string>());
}

}  // namespace armada::policy
