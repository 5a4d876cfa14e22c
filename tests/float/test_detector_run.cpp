// The detector run the service and the offline tools share: a rewind gives
// exactly the state of an uninterrupted run, a solve cut short never alerts
// by itself, and the rewind target never reaches back past a human-driven or
// vetted step.

#include <catch2/catch.hpp>

#include <chrono>
#include <optional>
#include <vector>

#include "armada/float_core/detector_run.hpp"
#include "process.hpp"
#include "synthetic_float.hpp"

namespace {

namespace fc = armada::float_core;
using armada::test::SyntheticShape;

std::shared_ptr<const fc::ExpertLibrary> library(const std::string& name) {
    const auto dir = armada::test::scratch_dir("detector-run-" + name);
    auto loaded = fc::ExpertLibrary::load(armada::test::write_synthetic_library(dir, SyntheticShape{}));
    REQUIRE(loaded.ok());
    return std::make_shared<const fc::ExpertLibrary>(std::move(loaded).value());
}

fc::RolloutPrefix prefix_of(const fc::EmbeddingMatrix& rows, int steps, int human_until = 0) {
    fc::RolloutPrefix prefix;
    for (int t = 1; t <= steps; ++t) {
        const auto row = fc::embedding_row(rows, t - 1);
        prefix.append({row.begin(), row.end()}, std::nullopt, t <= human_until);
    }
    return prefix;
}

std::vector<double> indices(fc::DetectorRun& run, const fc::EmbeddingMatrix& rows, int first, int last) {
    std::vector<double> out;
    for (int t = first; t <= last; ++t) {
        auto decision = run.step({fc::embedding_row(rows, t - 1), std::nullopt});
        REQUIRE(decision.ok());
        REQUIRE(decision->has_value());
        out.push_back((*decision)->reading.index);
    }
    return out;
}

}  // namespace

TEST_CASE("a run rewound onto its prefix continues exactly as a fresh run over the same steps") {
    const auto lib = library("rewind");
    const auto rows = armada::test::synthetic_rollout(SyntheticShape{}, 40, 0, 3);
    fc::DetectorRun fresh({}, lib);
    const auto expected = indices(fresh, rows, 1, 40);

    fc::DetectorRun rewound({}, lib);
    indices(rewound, rows, 1, 30);
    rewound.rewind(prefix_of(rows, 20), 0);
    CHECK(rewound.steps() == 20);
    CHECK(rewound.tracker().history().back().step == 20);
    CHECK(!rewound.last());  // its last reading was of step 30
    const auto after = indices(rewound, rows, 21, 40);
    for (std::size_t i = 0; i < after.size(); ++i) {
        // Equal up to the Sinkhorn tolerance: the solves start warm from other potentials.
        CHECK(after[i] == Approx(expected[20 + i]).margin(1e-4));
    }
}

// Every solve cut short by a 1 µs budget: a cut-short index never alerts by
// itself; one that crosses is finished first, and the finished index (the
// converged one) decides, so the alert comes no earlier than an unbudgeted
// run's and carries its index.
TEST_CASE("an index the time budget cut short never alerts by itself: the finished solve decides") {
    const auto lib = library("budget");
    const auto rows = armada::test::synthetic_rollout(SyntheticShape{}, 40, 15, 5);
    const double threshold = 0.12;
    fc::DetectorRun unbudgeted({}, lib);
    unbudgeted.set_threshold(threshold);
    const auto expected = indices(unbudgeted, rows, 1, 40);
    REQUIRE(unbudgeted.alert());

    fc::DetectorSpec spec;
    spec.float_options.budget = std::chrono::microseconds(1);
    fc::DetectorRun budgeted(spec, lib);
    budgeted.set_threshold(threshold);
    int cut_short = 0;
    std::optional<fc::Decision> alerted;
    for (int t = 1; t <= 40; ++t) {
        auto decision = budgeted.step({fc::embedding_row(rows, t - 1), std::nullopt});
        REQUIRE(decision.ok());
        REQUIRE(decision->has_value());
        const fc::Decision& d = **decision;
        cut_short += d.reading.out_of_time ? 1 : 0;
        if (d.alert) {
            CHECK_FALSE(d.reading.out_of_time);
            alerted = d;
        }
    }
    CHECK(cut_short > 0);  // the budget did cut solves short
    REQUIRE(alerted);
    const int step = alerted->alert->step;
    CHECK(step >= unbudgeted.alert()->step);
    CHECK(alerted->reading.index == Approx(expected[static_cast<std::size_t>(step - 1)]).margin(1e-4));
}

TEST_CASE("rewinds stop at the last human step and at a vetted step, even past the prefix") {
    const auto lib = library("floor");
    const auto rows = armada::test::synthetic_rollout(SyntheticShape{}, 40, 5, 7);
    fc::DetectorRun run({}, lib);
    run.set_threshold(0.0);  // every step crosses
    for (int t = 1; t <= 12; ++t) {
        REQUIRE(run.append({fc::embedding_row(rows, t - 1), std::nullopt}, t <= 8).ok());
    }
    run.set_human_floor(3);  // never lowers the floor
    CHECK(run.tracker().human_floor() == 8);
    auto human_step = run.evaluate(false);
    REQUIRE(human_step.ok());
    CHECK(!human_step->alert);  // may_alert false: recorded, no alert

    run.rewind(prefix_of(rows, 10, 8), 15);  // an alert at step 15 was called a false alarm
    CHECK(run.tracker().human_floor() == 15);
    run.rewind(prefix_of(rows, 10, 8), 0);
    CHECK(run.tracker().human_floor() == 8);
    REQUIRE(run.append({fc::embedding_row(rows, 10), std::nullopt}).ok());
    auto decision = run.evaluate();
    REQUIRE(decision.ok());
    REQUIRE(decision->alert);
    CHECK(decision->alert->step == 11);
    CHECK(decision->alert->rewind_step >= 8);
}
