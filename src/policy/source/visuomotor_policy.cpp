// What VisuomotorPolicy's types do without LibTorch; both the library and the
// armada-torch module link it.

#include "armada/policy/visuomotor_policy.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace armada::policy {

Result<void> PolicyShape::check() const {
    const auto in = [](int value, int low, int high, const char* name) -> Result<void> {
        if (value < low || value > high) {
            return Error{fmt::format("{} = {}: must lie in [{}, {}]", name, value, low, high)};
        }
        return success();
    };
    for (auto r : {in(embedding_dim, 8, 1024, "embedding_dim"), in(horizon, 1, 64, "horizon"),
                   in(image_size, 16, 256, "image_size"), in(channels, 4, 256, "channels"),
                   in(hidden, 16, 4096, "hidden"), in(modes, 1, 32, "modes")}) {
        if (!r) return r;
    }
    return success();
}

ActionChunk ChunkMixture::sample(std::mt19937& rng, double temperature) const {
    std::discrete_distribution<std::size_t> pick(weights.begin(), weights.end());
    const std::size_t mode = pick(rng);
    ActionChunk chunk = means[mode];
    if (temperature > 0.0) {
        std::normal_distribution<float> noise(0.0F, 1.0F);
        for (std::size_t t = 0; t < chunk.size(); ++t) {
            for (int k = 0; k < action_size; ++k) {
                chunk[t][static_cast<std::size_t>(k)] +=
                    static_cast<float>(temperature) * stds[mode][t][static_cast<std::size_t>(k)] * noise(rng);
            }
        }
    }
    return chunk;
}

const ActionChunk& ChunkMixture::most_likely() const {
    return means[static_cast<std::size_t>(std::max_element(weights.begin(), weights.end()) - weights.begin())];
}

}  // namespace armada::policy
