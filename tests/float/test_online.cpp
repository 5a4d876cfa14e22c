// The online state refuses bad embeddings without losing what it holds,
// evaluates on its stride, and prunes without changing what it reports.

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "armada/float_core/online_float.hpp"

namespace {

namespace fc = armada::float_core;

std::shared_ptr<const fc::ExpertLibrary> small_library() {
    fc::NpyMatrix a(3, 2);
    a << 1, 0, 0.7, 0.7, 0, 1;
    fc::NpyMatrix b(4, 2);
    b << 1, 0.1, 0.9, 0.4, 0.5, 0.8, 0.1, 1;
    auto library = fc::ExpertLibrary::from_matrices({a, b}, {"a", "b"});
    REQUIRE(library.ok());
    return std::make_shared<fc::ExpertLibrary>(std::move(library).value());
}

}  // namespace

TEST_CASE("bad embeddings are refused, naming the step, and change nothing") {
    fc::OnlineFloat online(small_library(), {});
    const std::vector<float> good{1.0F, 0.0F};
    REQUIRE(online.append(good).ok());
    const std::vector<float> wrong_size{1.0F, 0.0F, 0.0F};
    CHECK(online.append(wrong_size).error().message == "step 2: embedding has dimension 3, the expert library 2");
    const std::vector<float> nan{std::numeric_limits<float>::quiet_NaN(), 1.0F};
    CHECK(online.append(nan).error().message == "step 2: embedding holds a non-finite value");
    const std::vector<float> zero{0.0F, 0.0F};
    CHECK(online.append(zero).error().message == "step 2: embedding is a zero vector (cosine undefined)");
    CHECK(online.steps() == 1);
    auto evaluation = online.evaluate();
    REQUIRE(evaluation.ok());
    CHECK(evaluation->step == 1);
    CHECK(std::isfinite(evaluation->index));
}

TEST_CASE("a rollout longer than the library's L is refused") {
    fc::OnlineFloat online(small_library(), {});
    const std::vector<float> e{0.6F, 0.8F};
    for (int t = 0; t < 4; ++t) {
        REQUIRE(online.append(e).ok());
    }
    CHECK(online.append(e).error().message == "step 5: the rollout is longer than the expert library's L = 4");
}

TEST_CASE("step() evaluates every stride-th step, and lambda grows with the prefix") {
    fc::FloatOptions options;
    options.stride = 2;
    fc::OnlineFloat online(small_library(), options);
    const std::vector<std::vector<float>> rollout{{0, 1}, {0.2F, 1}, {1, 0.1F}, {-1, 0.2F}};
    std::vector<double> indices;
    for (std::size_t t = 0; t < rollout.size(); ++t) {
        auto evaluation = online.step(rollout[t]);
        REQUIRE(evaluation.ok());
        CHECK(evaluation->has_value() == ((t + 1) % 2 == 0));
        if (evaluation->has_value()) {
            indices.push_back((**evaluation).index);
        }
    }
    REQUIRE(indices.size() == 2);
    CHECK(indices[1] > indices[0]);
}

TEST_CASE("evaluate() before any step is an error") {
    fc::OnlineFloat online(small_library(), {});
    CHECK(online.evaluate().error().message == "no step to evaluate: append an embedding first");
}

TEST_CASE("a time budget cuts an evaluation short and says so, never stalls") {
    // A library large enough that one evaluation takes longer than 1 microsecond.
    std::vector<fc::NpyMatrix> demos;
    std::vector<std::string> names;
    for (int n = 0; n < 20; ++n) {
        fc::NpyMatrix demo = fc::NpyMatrix::Random(200, 16);
        demos.push_back(demo);
        names.push_back("demo_" + std::to_string(n));
    }
    auto library = fc::ExpertLibrary::from_matrices(demos, names);
    REQUIRE(library.ok());
    fc::FloatOptions options;
    options.budget = std::chrono::microseconds(1);
    options.sinkhorn.epsilon = 0.01;
    fc::OnlineFloat online(std::make_shared<fc::ExpertLibrary>(std::move(library).value()), options);
    const fc::NpyMatrix rollout = fc::NpyMatrix::Random(50, 16);
    bool cut_short = false;
    for (int t = 0; t < 50; ++t) {
        const std::vector<float> e(rollout.row(t).data(), rollout.row(t).data() + 16);
        auto evaluation = online.step(e);
        REQUIRE(evaluation.ok());
        const auto& result = **evaluation;
        CHECK(std::isfinite(result.index));
        CHECK(std::isfinite(result.marginal_error));
        if (result.out_of_time) {
            cut_short = true;
            CHECK(result.experts_solved < 20);
        }
    }
    CHECK(cut_short);
}

// Pruning skips only experts a bound proves cannot be the minimum, so it
// never changes what is reported: here two demonstrations near the rollout
// are solved at every step either way (bit for bit the same states), two far
// from it are pruned, and lambda and the matched expert are exactly those of
// solving all four.
TEST_CASE("pruning skips experts that cannot be the minimum and reports exactly the full computation's lambda") {
    constexpr int length = 40;
    constexpr int dimension = 8;
    std::mt19937 rng(7);
    std::normal_distribution<double> normal;
    fc::NpyMatrix base(length, dimension);
    for (int t = 0; t < length; ++t) {
        for (int k = 0; k < dimension; ++k) {
            base(t, k) = (t == 0 ? 0.0 : base(t - 1, k)) + (t == 0 ? 1.0 : 0.3) * normal(rng);
        }
    }
    const auto noisy = [&](double sign) {
        fc::NpyMatrix demo(length, dimension);
        for (int t = 0; t < length; ++t) {
            for (int k = 0; k < dimension; ++k) {
                demo(t, k) = sign * base(t, k) + 0.1 * normal(rng);
            }
        }
        return demo;
    };
    auto library = fc::ExpertLibrary::from_matrices({noisy(1), noisy(-1), noisy(1), noisy(-1)},
                                                    {"near_a", "far_a", "near_b", "far_b"});
    REQUIRE(library.ok());
    const auto shared = std::make_shared<fc::ExpertLibrary>(std::move(library).value());
    const fc::NpyMatrix rollout = noisy(1);

    fc::FloatOptions pruning;
    pruning.prune = true;
    fc::FloatOptions full = pruning;
    full.prune = false;
    fc::OnlineFloat pruned_run(shared, pruning);
    fc::OnlineFloat full_run(shared, full);
    int pruned_total = 0;
    for (int t = 0; t < length; ++t) {
        std::vector<float> embedding(dimension);
        for (int k = 0; k < dimension; ++k) {
            embedding[static_cast<std::size_t>(k)] = static_cast<float>(rollout(t, k));
        }
        auto pruned = pruned_run.step(embedding);
        auto all = full_run.step(embedding);
        REQUIRE(pruned.ok());
        REQUIRE(all.ok());
        INFO("step " << t + 1);
        CHECK((**pruned).index == (**all).index);
        CHECK((**pruned).expert == (**all).expert);
        CHECK((**all).experts_pruned == 0);
        pruned_total += (**pruned).experts_pruned;
        for (std::size_t n = 0; n < 4; ++n) {
            if (std::isnan((**pruned).expert_indices[n])) {
                CHECK((**all).expert_indices[n] > (**all).index);  // a pruned expert was not the minimum
            }
        }
    }
    CHECK(pruned_total >= 2 * (length - 5));  // the far pair, from the first steps on
}
