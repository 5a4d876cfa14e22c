// The baselines behind the detector interface: STAC's MMD^2 against a hand
// computation, its overlap bookkeeping, the nearest-neighbour distance, and
// bad action samples refused without changing the score.

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "armada/float_core/detector.hpp"

namespace {

namespace fc = armada::float_core;

// count chunks of `horizon` 1-d actions; chunk n predicts value(step + k, n) for its k-th action.
std::vector<float> batch(int first_step, int count, int horizon, float (*value)(int, int)) {
    std::vector<float> out;
    for (int n = 0; n < count; ++n) {
        for (int k = 0; k < horizon; ++k) out.push_back(value(first_step + k, n));
    }
    return out;
}

float consistent(int step, int n) {
    return 0.1F * static_cast<float>(step) + 0.01F * static_cast<float>(n);
}

std::unique_ptr<fc::Detector> stac() {
    fc::DetectorSpec spec;
    spec.kind = fc::DetectorKind::stac;
    return fc::make_detector(spec, nullptr);
}

double index_of(fc::Detector& d) {
    auto reading = d.evaluate();
    REQUIRE(reading.ok());
    return reading->index;
}

}  // namespace

TEST_CASE("STAC's MMD^2 matches a hand computation with the median-distance bandwidth") {
    Eigen::MatrixXd a(2, 1), b(2, 1);
    a << 0, 1;
    b << 2, 3;
    // Pooled pairwise distances 1, 1, 1, 2, 2, 3: median 1.5.
    const auto k = [](double d) { return std::exp(-d * d / (2 * 1.5 * 1.5)); };
    const double within = (2 * k(0) + 2 * k(1)) / 4;
    const double across = (k(2) + k(3) + k(1) + k(2)) / 4;
    CHECK(fc::mmd2_rbf_median(a, b) == Approx(2 * within - 2 * across).epsilon(1e-12));
    CHECK(fc::mmd2_rbf_median(a, a) == Approx(0.0).margin(1e-12));
    CHECK(fc::mmd2_rbf_median(b, a) == Approx(fc::mmd2_rbf_median(a, b)).epsilon(1e-12));
}

TEST_CASE("STAC compares only the steps two consecutive batches both predict") {
    const int count = 4, horizon = 6, every = 2;
    auto d = stac();
    const std::vector<float> embedding{1.0F};
    for (int step = 1; step <= 9; ++step) {
        std::vector<float> values = batch(step, count, horizon, consistent);
        fc::StepInput input{embedding, std::nullopt};
        if ((step - 1) % every == 0) input.actions = fc::ActionBatch{values, count, horizon, 1};
        REQUIRE(d->append(input).ok());
    }
    // Each batch agrees with the previous one wherever they overlap.
    CHECK(index_of(*d) == Approx(0.0).margin(1e-12));
    CHECK(d->steps() == 9);

    // A batch that changes its mind adds the MMD^2 of the overlap, nothing else.
    const auto changed = [](int step, int n) { return consistent(step, n) + (n % 2 == 0 ? 0.5F : -0.5F); };
    std::vector<float> values = batch(10, count, horizon, changed);
    REQUIRE(d->append({embedding, fc::ActionBatch{values, count, horizon, 1}}).ok());
    const auto previous = batch(9 - (9 - 1) % every, count, horizon, consistent);  // the batch of step 9
    Eigen::MatrixXd old_tail(count, horizon - 1), new_head(count, horizon - 1);
    for (int n = 0; n < count; ++n) {
        for (int k = 0; k < horizon - 1; ++k) {
            old_tail(n, k) = previous[static_cast<std::size_t>(n * horizon + k + 1)];
            new_head(n, k) = values[static_cast<std::size_t>(n * horizon + k)];
        }
    }
    CHECK(index_of(*d) == Approx(fc::mmd2_rbf_median(old_tail, new_head)).epsilon(1e-9));
    CHECK(index_of(*d) > 0.1);
}

TEST_CASE("STAC refuses malformed action samples, naming what is wrong, and keeps its score") {
    auto d = stac();
    const std::vector<float> embedding{1.0F};
    const auto good = batch(1, 3, 4, consistent);
    REQUIRE(d->append({embedding, fc::ActionBatch{good, 3, 4, 1}}).ok());
    const std::vector<float> short_batch(5, 0.0F);
    CHECK(d->append({embedding, fc::ActionBatch{short_batch, 3, 4, 1}}).error().message ==
          "action samples: 5 values do not make 3 chunks of 4 x 1 (at least 2 chunks)");
    auto bad = good;
    bad[2] = std::numeric_limits<float>::infinity();
    CHECK(d->append({embedding, fc::ActionBatch{bad, 3, 4, 1}}).error().message ==
          "action samples: a value is not finite");
    CHECK(d->steps() == 1);
    CHECK(index_of(*d) == 0.0);
}

TEST_CASE("the nearest-neighbour baseline adds each step's distance to the closest expert row over L") {
    fc::NpyMatrix a(2, 2), b(4, 2);
    a << 1, 0, 1, 0;
    b << 0, 1, 0, 1, 0, 1, 0, 1;
    auto library = fc::ExpertLibrary::from_matrices({a, b}, {"a", "b"});
    REQUIRE(library.ok());
    fc::DetectorSpec spec;
    spec.kind = fc::DetectorKind::nearest_neighbour;
    auto d = fc::make_detector(spec, std::make_shared<fc::ExpertLibrary>(std::move(library).value()));
    const std::vector<float> on_expert{0.0F, 2.0F}, diagonal{-1.0F, -1.0F}, wrong{1.0F, 0.0F, 0.0F};
    REQUIRE(d->append({on_expert, std::nullopt}).ok());
    CHECK(index_of(*d) == Approx(0.0).margin(1e-7));
    REQUIRE(d->append({diagonal, std::nullopt}).ok());
    // The closest rows are (1, 0) and (0, 1), both at 1 - cos = 1 + 1/sqrt(2); L = 4.
    CHECK(index_of(*d) == Approx((1.0 + 1.0 / std::sqrt(2.0)) / 4.0).epsilon(1e-6));
    CHECK(d->append({wrong, std::nullopt}).error().message == "embedding has 3 values, the expert library 2");
    CHECK(d->steps() == 2);
}

TEST_CASE("detector kinds have their configuration names, and only STAC reads action samples") {
    CHECK(std::string(fc::detector_kind_name(fc::DetectorKind::stac)) == "stac");
    CHECK(std::string(fc::detector_kind_name(fc::DetectorKind::nearest_neighbour)) == "nearest_neighbour");
    CHECK(fc::needs_action_samples(fc::DetectorKind::stac));
    CHECK_FALSE(fc::needs_action_samples(fc::DetectorKind::float_ot));
}
