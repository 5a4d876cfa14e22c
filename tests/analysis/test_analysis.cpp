// Metrics from a hand-built recording with known outcomes (known_session.hpp)
// equal the values worked out by hand; broken messages are counted, not fatal.

#include <catch2/catch.hpp>

#include <cmath>

#include "armada/analysis/report.hpp"
#include "armada/analysis/svg.hpp"
#include "armada/recording/recording.hpp"
#include "known_session.hpp"
#include "process.hpp"

namespace {

using Catch::Matchers::WithinAbs;
namespace analysis = armada::analysis;

analysis::Analysis analyse(const std::string& path) {
    auto loaded = armada::recording::load({path}, {.observations = false, .progress = {}});
    REQUIRE(loaded.ok());
    return analysis::analyze(loaded.value());
}

const analysis::DetectionMetrics& group(const std::vector<analysis::DetectionMetrics>& groups,
                                        const std::string& round) {
    for (const auto& g : groups) {
        if (g.policy_version == round) return g;
    }
    FAIL("no group for round " << round);
    throw std::logic_error("unreachable");
}

}  // namespace

TEST_CASE("the paper's metrics of a hand-built recording equal the hand-computed values") {
    const std::string path = armada::test::scratch_dir("analysis-known") + "/known.mcap";
    armada::test::KnownSession(path).write();
    const auto a = analyse(path);

    REQUIRE(a.episodes.size() == 8);
    REQUIRE(a.operator_groups.size() == 2);
    CHECK(a.operator_groups[0].policy_version == "v1");  // rounds in the order they started
    const auto& v1 = group(a.operator_groups, "v1");
    CHECK(v1.detector == "float");
    CHECK(v1.labels == analysis::Labels::operators);
    CHECK(v1.episodes == 5);
    CHECK(v1.failures == 2);
    CHECK(v1.successes == 3);
    CHECK(v1.true_positives == 1);
    CHECK(v1.false_negatives == 1);
    CHECK(v1.false_positives == 1);
    CHECK(v1.true_negatives == 2);
    CHECK(v1.discarded == 1);
    CHECK(v1.unfinished == 1);
    CHECK(v1.unlabelled == 0);
    CHECK_THAT(*v1.tpr, WithinAbs(0.5, 1e-12));
    CHECK_THAT(*v1.tnr, WithinAbs(2.0 / 3.0, 1e-12));
    CHECK_THAT(*v1.accuracy, WithinAbs(7.0 / 12.0, 1e-12));
    CHECK_THAT(*v1.success_rate, WithinAbs(0.6, 1e-12));
    CHECK_THAT(*v1.weighted_accuracy, WithinAbs(17.0 / 30.0, 1e-12));
    CHECK(v1.negative_steps == 25);
    CHECK(v1.true_negative_steps == 24);
    CHECK_THAT(*v1.sample_tnr, WithinAbs(0.96, 1e-12));
    CHECK_THAT(*v1.final_success_rate, WithinAbs(0.8, 1e-12));
    CHECK(v1.steps == 41);
    CHECK(v1.human_steps == 6);
    CHECK_THAT(*v1.human_intervention_rate, WithinAbs(6.0 / 41.0, 1e-12));
    CHECK(v1.rewinds == 2);
    CHECK(v1.rewound_steps == 5);
    CHECK(v1.takeovers == 1);

    // Wilson's interval for TPR 1/2: 0.5 [0.0945, 0.9055].
    CHECK_THAT(v1.tpr_interval().low, WithinAbs(0.0945, 1e-4));
    CHECK_THAT(v1.tpr_interval().high, WithinAbs(0.9055, 1e-4));

    const auto& v2 = group(a.operator_groups, "v2");
    CHECK(v2.episodes == 1);
    CHECK_FALSE(v2.tpr.has_value());  // no failure: a rate over nothing is absent, not 0
    CHECK(*v2.tnr == 1.0);
    CHECK_FALSE(v2.accuracy.has_value());
    CHECK_FALSE(v2.weighted_accuracy.has_value());
    CHECK(*v2.sample_tnr == 1.0);

    // Against the ground truth: B was fine and E would have failed.
    REQUIRE(a.truth_groups.size() == 2);
    const auto& t1 = group(a.truth_groups, "v1");
    CHECK(t1.labels == analysis::Labels::ground_truth);
    CHECK(t1.episodes == 6);
    CHECK(t1.failures == 2);
    CHECK(t1.successes == 4);
    CHECK(t1.true_positives == 0);
    CHECK(t1.false_negatives == 2);
    CHECK(t1.false_positives == 2);
    CHECK(t1.true_negatives == 2);
    CHECK(t1.unfinished == 1);
    CHECK(t1.discarded == 0);
    CHECK(*t1.tpr == 0.0);
    CHECK_THAT(*t1.tnr, WithinAbs(0.5, 1e-12));
    CHECK_THAT(*t1.accuracy, WithinAbs(0.25, 1e-12));
    CHECK_THAT(*t1.success_rate, WithinAbs(4.0 / 6.0, 1e-12));
    CHECK_THAT(*t1.weighted_accuracy, WithinAbs(1.0 / 6.0, 1e-12));
    CHECK(t1.negative_steps == 30);
    CHECK(t1.true_negative_steps == 28);
    CHECK_THAT(*t1.final_success_rate, WithinAbs(4.0 / 6.0, 1e-12));
    CHECK(t1.steps == 44);
    CHECK_THAT(*t1.human_intervention_rate, WithinAbs(6.0 / 44.0, 1e-12));
    CHECK(t1.tpr_interval().low == 0.0);
    CHECK_THAT(t1.tpr_interval().high, WithinAbs(0.6576, 1e-4));  // Wilson at 0 of 2
    CHECK(*group(a.truth_groups, "v2").tnr == 1.0);
    CHECK(a.episodes[1].truth->policy_would_succeed);
    CHECK_FALSE(a.episodes.back().truth.has_value());  // F never ended

    const auto& f = a.fleet;
    CHECK(f.requests == 3);
    CHECK(f.served == 2);
    CHECK(f.unserved == 1);
    CHECK_THAT(f.queue_wait_ms.p50, WithinAbs(1750.0, 1e-6));
    CHECK_THAT(f.queue_wait_ms.max, WithinAbs(2500.0, 1e-6));
    CHECK(f.alert_latency_ms.count == 2);
    CHECK_THAT(f.alert_latency_ms.p50, WithinAbs(4.0, 1e-6));
    CHECK_THAT(f.index_latency_ms.p99, WithinAbs(1.0, 1e-9));
    REQUIRE(f.operators.size() == 2);
    CHECK(f.operators[0].operator_id == "op1");
    CHECK_THAT(f.operators[0].busy_s, WithinAbs(20.0, 1e-9));
    CHECK_THAT(*f.operators[0].occupancy, WithinAbs(0.2, 1e-9));
    CHECK_THAT(*f.operators[1].occupancy, WithinAbs(0.4, 1e-9));
    CHECK_THAT(*f.occupancy, WithinAbs(40.0 / 150.0, 1e-9));

    // The episode that was rewound: its steps as they stand, in order.
    const auto& b = a.episodes[1];
    REQUIRE(b.id.robot_id == "r1");
    REQUIRE(b.id.episode == 1);
    CHECK(b.outcome == armada::recording::Outcome::policy_failure);
    CHECK(b.operators == std::set<std::string>{"op1"});
    std::vector<std::uint32_t> steps;
    for (const auto& st : b.steps) steps.push_back(st.step);
    CHECK(steps == std::vector<std::uint32_t>{1, 2, 3, 4, 5, 6, 7, 8});
    CHECK(b.rewound_steps == 3);
    CHECK(b.human_steps() == 6);
}

TEST_CASE("the JSON, the table and the HTML report carry the metrics") {
    const std::string path = armada::test::scratch_dir("analysis-outputs") + "/known.mcap";
    armada::test::KnownSession(path).write();
    const auto a = analyse(path);
    const auto json = analysis::to_json(a);
    CHECK(json["operator_labels"][0]["tpr"] == 0.5);
    CHECK(json["operator_labels"][0]["labels"] == "operators");
    CHECK(json["operator_labels"][1]["tpr"].is_null());
    CHECK(json["ground_truth"][0]["tpr"] == 0.0);
    CHECK(json["ground_truth"][0]["labels"] == "ground_truth");
    CHECK(json["ground_truth"][0]["tnr_interval"]["value"] == 0.5);
    // The rates that are no single share of episodes: bootstrap intervals around the value itself.
    for (const char* rate : {"accuracy", "weighted_accuracy", "sample_tnr", "human_intervention_rate"}) {
        INFO(rate);
        const auto& group = json["operator_labels"][0];
        const auto& interval = group[std::string(rate) + "_interval"];
        CHECK(interval["value"] == group[rate]);
        CHECK(interval["low"].get<double>() <= group[rate].get<double>());
        CHECK(interval["high"].get<double>() >= group[rate].get<double>());
        CHECK(interval["high"].get<double>() - interval["low"].get<double>() > 0.01);  // six episodes: wide
    }
    CHECK(json["fleet"]["human_intervention_rate_interval"]["value"] == json["fleet"]["human_intervention_rate"]);
    CHECK(json["fleet"]["unserved"] == 1);
    CHECK(json["episodes"].size() == 8);
    CHECK(json["episodes"][1]["outcome"] == "policy_failure");
    const std::string table = analysis::render_table(a);
    CHECK_THAT(table, Catch::Contains("against the ground truth"));
    CHECK_THAT(table, Catch::Contains("pick_place   v1         float       6    2    4    0.00 [0.00,0.66]    0.50 "
                                      "[0.15,0.85]  0.250  0.167  0.933  0.667  0.667  0.136"));
    CHECK_THAT(table, Catch::Contains("against the operators' labels"));
    CHECK_THAT(table, Catch::Contains("pick_place   v1         float       5    2    3    0.50 [0.09,0.91]    0.67 "
                                      "[0.21,0.94]  0.583  0.567  0.960  0.600  0.800  0.146"));
    const std::string html = analysis::render_html(a);
    CHECK_THAT(html, Catch::Contains("<svg"));
    CHECK_THAT(html, Catch::Contains("r1 #1 v1"));  // the rewound episode's FLOAT curve
    CHECK_THAT(html, Catch::Contains("alert at 5 (rewind to 2)"));
    CHECK_THAT(html, Catch::Contains("op2 (40%)"));  // the occupancy timeline
    CHECK_THAT(html, Catch::Contains("Against the ground truth"));
    CHECK_THAT(html, Catch::Contains("Against the operators' labels"));
    CHECK_THAT(html, Catch::Contains("0.500<br><small>[0.09, 0.91]</small>"));  // TPR with its interval
    CHECK_THAT(html, Catch::Contains("pick_place v1 float (δ 10.0 → 7.5)"));    // the calibration plot's legend
    REQUIRE(a.thresholds.size() == 2);
    CHECK(json["thresholds"][1]["delta"] == 7.5);
}

TEST_CASE("messages that do not decode are counted and named, and the rest is analysed") {
    const std::string dir = armada::test::scratch_dir("analysis-broken-messages");
    {
        armada::test::RecordingBuilder out(dir + "/broken.mcap");
        out.add_bytes<armada::msg::PolicyEmbedding>({0x00, 0x01, 0x00, 0x00, 0xff, 0xff, 0xff, 0x7f}, 5);
        armada::msg::EpisodeEvent e;
        e.robot_id("r9");
        e.kind(armada::msg::EVENT_EPISODE_START);
        out.add(e, 6);
        out.close();
    }
    auto loaded = armada::recording::load({dir + "/broken.mcap"});
    REQUIRE(loaded.ok());
    CHECK(loaded->undecodable == 1);
    REQUIRE(loaded->warnings.size() == 1);
    CHECK_THAT(loaded->warnings[0], Catch::Contains("broken.mcap: message 0 on 'armada/policy_embedding'"));
    CHECK(loaded->events.size() == 1);
}

TEST_CASE("report axes take round ticks and label them with the decimals their step needs") {
    using armada::analysis::svg::nice_ticks;
    using armada::analysis::svg::tick_label;
    CHECK(nice_ticks(0, 0.13, 3) == std::vector<double>{0, 0.05, 0.1, 0.15});
    CHECK(nice_ticks(0, 100, 4) == std::vector<double>{0, 25, 50, 75, 100});
    CHECK(nice_ticks(0, 53.5, 8) == std::vector<double>{0, 10, 20, 30, 40, 50, 60});
    CHECK(nice_ticks(0, 7, 4) == std::vector<double>{0, 2, 4, 6, 8});
    // Degenerate ranges still give an axis, never an empty one.
    CHECK(nice_ticks(3, 3, 4).size() >= 2);
    CHECK(nice_ticks(0, std::nan(""), 4).size() >= 2);
    CHECK(tick_label(0.1, 0.05) == "0.10");
    CHECK(tick_label(0.75, 0.25) == "0.75");
    CHECK(tick_label(7.5, 2.5) == "7.5");
    CHECK(tick_label(50, 25) == "50");
    CHECK(tick_label(0.3, 0.1) == "0.3");
}
