// FLOAT against an independent reference: POT solves the same problems
// (reference_cases.py, run by CTest before these tests) and the C++ paths
// must agree — the double path within 1e-6 relative at the same epsilon and
// stop rule, the fast path within 1e-4 of the converged value, and both
// within the entropic bound of exact OT.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>

#include "armada/float_core/expert_library.hpp"
#include "armada/float_core/online_float.hpp"

namespace {

namespace fc = armada::float_core;

struct ReferenceCase {
    nlohmann::json data;
    std::shared_ptr<const fc::ExpertLibrary> library;
    fc::EmbeddingMatrix rollout;  // float, as a robot publishes it
};

std::vector<ReferenceCase> load_cases() {
    const std::string dir = ARMADA_FLOAT_REFERENCE_DIR;
    std::ifstream in(dir + "/cases.json");
    REQUIRE(in.good());
    const auto all = nlohmann::json::parse(in);
    std::vector<ReferenceCase> cases;
    for (const auto& data : all["cases"]) {
        auto library = fc::ExpertLibrary::load(data["dir"].get<std::string>() + "/experts");
        REQUIRE(library.ok());
        auto rollout = fc::read_npy(data["dir"].get<std::string>() + "/rollout.npy");
        REQUIRE(rollout.ok());
        REQUIRE(library->max_length() == data["length"].get<int>());
        cases.push_back(
            {data, std::make_shared<fc::ExpertLibrary>(std::move(library).value()), rollout->cast<float>()});
    }
    REQUIRE(cases.size() >= 5);
    return cases;
}

std::span<const float> row(const fc::EmbeddingMatrix& m, int r) {
    return fc::embedding_row(m, r);
}

fc::FloatOptions options_for(const ReferenceCase& c, fc::Precision precision) {
    fc::FloatOptions options;
    options.sinkhorn.epsilon = c.data["epsilon"].get<double>();
    options.precision = precision;
    options.prune = false;
    return options;
}

double entropy(const std::vector<double>& weights) {
    double h = 0.0;
    for (double w : weights) {
        h -= w * std::log(w);
    }
    return h;
}

}  // namespace

TEST_CASE("the double path matches POT's ot.sinkhorn within 1e-6 relative") {
    for (const auto& c : load_cases()) {
        INFO("case " << c.data["name"].get<std::string>());
        fc::OnlineFloat online(c.library, options_for(c, fc::Precision::reference));
        const int steps = c.data["steps"].get<int>();
        double worst = 0.0;
        for (int t = 1; t <= steps; ++t) {
            REQUIRE(online.append(row(c.rollout, t - 1)).ok());
            auto evaluation = online.evaluate();
            REQUIRE(evaluation.ok());
            const auto& expected = c.data["partial"][static_cast<std::size_t>(t - 1)];
            for (std::size_t n = 0; n < expected.size(); ++n) {
                const double pot = expected[n].get<double>();
                const double ours = evaluation->expert_indices[n];
                const double relative = std::abs(ours - pot) / std::max(std::abs(pot), 1e-300);
                worst = std::max(worst, relative);
                INFO("t0 " << t << " expert " << n << " ours " << ours << " POT " << pot);
                CHECK(relative < 1e-6);
            }
        }
        WARN(c.data["name"].get<std::string>() << ": worst relative |lambda - POT| " << worst);
    }
}

TEST_CASE("the fast path stays within 1e-4 of the converged value, pruned or not") {
    for (const bool prune : {false, true}) {
        for (const auto& c : load_cases()) {
            INFO("case " << c.data["name"].get<std::string>() << (prune ? " pruned" : ""));
            auto options = options_for(c, fc::Precision::fast);
            options.prune = prune;
            fc::OnlineFloat online(c.library, options);
            const int steps = c.data["steps"].get<int>();
            double worst = 0.0;
            for (int t = 1; t <= steps; ++t) {
                auto evaluation = online.step(row(c.rollout, t - 1));
                REQUIRE(evaluation.ok());
                REQUIRE(evaluation->has_value());
                const auto& e = **evaluation;
                INFO("t0 " << t << " iterations " << e.iterations << " error " << e.marginal_error);
                if (options.sinkhorn.epsilon >= 0.02) {
                    CHECK(e.converged);
                } else {
                    // Slow convergence (small epsilon, t0 near L) is allowed if reported.
                    CHECK(std::isfinite(e.marginal_error));
                    CHECK(e.converged == (e.marginal_error < options.fast_tolerance));
                }
                const auto& converged = c.data["partial_converged"][static_cast<std::size_t>(t - 1)];
                double minimum = std::numeric_limits<double>::infinity();
                for (std::size_t n = 0; n < converged.size(); ++n) {
                    if (converged[n].is_null()) {
                        continue;  // POT itself did not converge within its cap here
                    }
                    const double pot = converged[n].get<double>();
                    minimum = std::min(minimum, pot);
                    if (!prune) {
                        INFO("t0 " << t << " expert " << n);
                        CHECK(std::abs(e.expert_indices[n] - pot) < 1e-4);
                    }
                }
                if (std::isfinite(minimum)) {
                    INFO("t0 " << t << " lambda " << e.index << " POT min " << minimum);
                    CHECK(std::abs(e.index - minimum) < 1e-4);
                    worst = std::max(worst, std::abs(e.index - minimum));
                }
            }
            if (!prune) {
                WARN(c.data["name"].get<std::string>() << ": worst |lambda - POT converged| " << worst);
            }
        }
    }
}

TEST_CASE("balanced-argmin selects POT's balanced minimiser and reports its partial cost") {
    for (const auto& c : load_cases()) {
        INFO("case " << c.data["name"].get<std::string>());
        auto options = options_for(c, fc::Precision::reference);
        options.selection = fc::ExpertSelection::balanced_argmin;
        fc::OnlineFloat online(c.library, options);
        const int steps = c.data["steps"].get<int>();
        for (int t = 1; t <= steps; ++t) {
            REQUIRE(online.append(row(c.rollout, t - 1)).ok());
            auto evaluation = online.evaluate();
            REQUIRE(evaluation.ok());
            const auto& balanced = c.data["balanced"][static_cast<std::size_t>(t - 1)];
            std::size_t argmin = 0;
            for (std::size_t n = 1; n < balanced.size(); ++n) {
                if (balanced[n].get<double>() < balanced[argmin].get<double>()) {
                    argmin = n;
                }
            }
            // A near tie may resolve either way within the solver's tolerance.
            const double gap = std::abs(balanced[static_cast<std::size_t>(evaluation->expert)].get<double>() -
                                        balanced[argmin].get<double>());
            INFO("t0 " << t);
            CHECK(gap < 1e-9);
            const double pot =
                c.data["partial"][static_cast<std::size_t>(t - 1)][static_cast<std::size_t>(evaluation->expert)]
                    .get<double>();
            CHECK(std::abs(evaluation->index - pot) <= 1e-6 * std::abs(pot));
        }
    }
}

TEST_CASE("entropic lambda is within epsilon * H of exact OT (ot.emd2)") {
    int compared = 0;
    for (const auto& c : load_cases()) {
        if (c.data["exact"][0][0].is_null()) {
            continue;
        }
        INFO("case " << c.data["name"].get<std::string>());
        const int length = c.data["length"].get<int>();
        const double epsilon = c.data["epsilon"].get<double>();
        // Both marginals are uniform over L: min(H(a), H(b)) = log L.
        const double bound = epsilon * entropy(std::vector<double>(static_cast<std::size_t>(length), 1.0 / length));
        fc::OnlineFloat online(c.library, options_for(c, fc::Precision::fast));
        for (int t = 1; t <= c.data["steps"].get<int>(); ++t) {
            auto evaluation = online.step(row(c.rollout, t - 1));
            REQUIRE(evaluation.ok());
            const auto& exact = c.data["exact"][static_cast<std::size_t>(t - 1)];
            for (std::size_t n = 0; n < exact.size(); ++n) {
                const double gap = (**evaluation).expert_indices[n] - exact[n].get<double>();
                INFO("t0 " << t << " expert " << n << " gap " << gap << " bound " << bound);
                CHECK(gap >= -1e-6);
                CHECK(gap <= bound + 1e-6);
                ++compared;
            }
        }
    }
    CHECK(compared > 50);
}

// The decision FLOAT exists for: the first step above a threshold. The fast
// path's stop rule is not a proven bound on lambda's error (docs/float.md),
// so the alert step is checked against the converged (POT, 1e-13) series for
// every threshold that no converged value lies within the 1e-4 tolerance of.
TEST_CASE("the fast path alerts at the converged solve's step") {
    int thresholds_checked = 0;
    for (const auto& c : load_cases()) {
        const int steps = c.data["steps"].get<int>();
        std::vector<double> converged(static_cast<std::size_t>(steps), std::numeric_limits<double>::quiet_NaN());
        bool complete = true;
        for (int t = 1; t <= steps; ++t) {
            double minimum = std::numeric_limits<double>::infinity();
            for (const auto& value : c.data["partial_converged"][static_cast<std::size_t>(t - 1)]) {
                if (value.is_null()) {
                    complete = false;
                } else {
                    minimum = std::min(minimum, value.get<double>());
                }
            }
            converged[static_cast<std::size_t>(t - 1)] = minimum;
        }
        if (!complete) {
            continue;  // POT did not converge everywhere: no reference decision
        }
        auto options = options_for(c, fc::Precision::fast);
        options.prune = true;  // as the service runs
        fc::OnlineFloat online(c.library, options);
        std::vector<double> fast;
        for (int t = 1; t <= steps; ++t) {
            auto evaluation = online.step(row(c.rollout, t - 1));
            REQUIRE(evaluation.ok());
            fast.push_back((*evaluation)->index);
        }
        const auto first_above = [](const std::vector<double>& series, double threshold) {
            for (std::size_t t = 0; t < series.size(); ++t) {
                if (series[t] > threshold) return static_cast<int>(t) + 1;
            }
            return -1;
        };
        for (int t = 1; t < steps; ++t) {
            const double threshold =
                0.5 * (converged[static_cast<std::size_t>(t - 1)] + converged[static_cast<std::size_t>(t)]);
            const bool clear = std::none_of(converged.begin(), converged.end(),
                                            [&](double v) { return std::abs(v - threshold) < 1e-4; });
            if (!clear) continue;
            INFO("case " << c.data["name"].get<std::string>() << " threshold " << threshold);
            CHECK(first_above(fast, threshold) == first_above(converged, threshold));
            ++thresholds_checked;
        }
    }
    WARN(thresholds_checked << " thresholds checked");
    CHECK(thresholds_checked >= 20);
}
