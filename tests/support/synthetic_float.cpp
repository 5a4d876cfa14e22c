#include "synthetic_float.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <random>

#include <fmt/format.h>

namespace armada::test {

namespace fc = float_core;

namespace {

// The shared base trajectory: a smooth random walk, the same for every seed.
fc::EmbeddingMatrix base_trajectory(const SyntheticShape& shape) {
    std::mt19937 rng(12345);
    std::normal_distribution<float> step(0.0F, 0.3F);
    fc::EmbeddingMatrix base(shape.length, shape.dimension);
    for (int c = 0; c < shape.dimension; ++c) {
        base(0, c) = step(rng) * 3.0F;
    }
    for (int r = 1; r < shape.length; ++r) {
        for (int c = 0; c < shape.dimension; ++c) {
            base(r, c) = base(r - 1, c) + step(rng);
        }
    }
    return base;
}

}  // namespace

std::string write_synthetic_library(const std::string& dir, const SyntheticShape& shape, unsigned seed) {
    std::filesystem::create_directories(dir);
    const fc::EmbeddingMatrix base = base_trajectory(shape);
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0.0F, 0.15F);
    for (int n = 0; n < shape.experts; ++n) {
        // Demonstrations differ in length a little, as real ones do.
        const int length = shape.length - (n % 3) * 2;
        fc::EmbeddingMatrix demo(length, shape.dimension);
        for (int r = 0; r < length; ++r) {
            for (int c = 0; c < shape.dimension; ++c) {
                demo(r, c) = base(r, c) + noise(rng);
            }
        }
        REQUIRE(fc::write_npy(fmt::format("{}/demo_{:02}.npy", dir, n), demo).ok());
    }
    return dir;
}

fc::EmbeddingMatrix synthetic_rollout(const SyntheticShape& shape, int steps, int diverge_at, unsigned seed) {
    const fc::EmbeddingMatrix base = base_trajectory(shape);
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0.0F, 0.2F);
    std::normal_distribution<float> drift_direction(0.0F, 1.0F);
    std::vector<float> drift(static_cast<std::size_t>(shape.dimension));
    for (auto& d : drift) {
        d = drift_direction(rng) * 0.6F;
    }
    fc::EmbeddingMatrix rollout(steps, shape.dimension);
    for (int r = 0; r < steps; ++r) {
        const int away = diverge_at > 0 && r + 1 >= diverge_at ? r + 2 - diverge_at : 0;
        const int along = std::min(r, shape.length - 1);
        for (int c = 0; c < shape.dimension; ++c) {
            rollout(r, c) = base(along, c) + noise(rng) + drift[static_cast<std::size_t>(c)] * static_cast<float>(away);
        }
    }
    return rollout;
}

}  // namespace armada::test
