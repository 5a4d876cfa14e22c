#include "armada/analysis/report.hpp"

#include <fmt/format.h>

#include "armada/messages/episodes.hpp"

namespace armada::analysis {

namespace {

nlohmann::json optional(const std::optional<double>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

nlohmann::json to_json(const Distribution& d) {
    return {{"count", d.count}, {"p50", d.p50}, {"p90", d.p90}, {"p99", d.p99}, {"max", d.max}, {"mean", d.mean}};
}

std::string rate(const std::optional<double>& v) {
    return v ? fmt::format("{:.3f}", *v) : "-";
}

std::string with_interval(const Estimate& e) {
    return e.value ? fmt::format("{:.2f} [{:.2f},{:.2f}]", *e.value, e.low, e.high) : "-";
}

}  // namespace

nlohmann::json to_json(const DetectionMetrics& m) {
    return {{"task", m.task},
            {"policy_version", m.policy_version},
            {"detector", m.detector},
            {"labels", labels_name(m.labels)},
            {"episodes", m.episodes},
            {"successes", m.successes},
            {"failures", m.failures},
            {"true_positives", m.true_positives},
            {"false_negatives", m.false_negatives},
            {"false_positives", m.false_positives},
            {"true_negatives", m.true_negatives},
            {"discarded", m.discarded},
            {"unfinished", m.unfinished},
            {"unlabelled", m.unlabelled},
            {"tpr", optional(m.tpr)},
            {"tpr_interval", to_json(m.tpr_interval())},
            {"tnr", optional(m.tnr)},
            {"tnr_interval", to_json(m.tnr_interval())},
            {"accuracy", optional(m.accuracy)},
            {"accuracy_interval", to_json(m.accuracy_interval)},
            {"weighted_accuracy", optional(m.weighted_accuracy)},
            {"weighted_accuracy_interval", to_json(m.weighted_accuracy_interval)},
            {"success_rate", optional(m.success_rate)},
            {"success_rate_interval", to_json(m.success_rate_interval())},
            {"sample_tnr", optional(m.sample_tnr)},
            {"sample_tnr_interval", to_json(m.sample_tnr_interval)},
            {"negative_steps", m.negative_steps},
            {"true_negative_steps", m.true_negative_steps},
            {"final_success_rate", optional(m.final_success_rate)},
            {"final_success_rate_interval", to_json(m.final_success_rate_interval())},
            {"steps", m.steps},
            {"human_steps", m.human_steps},
            {"human_intervention_rate", optional(m.human_intervention_rate)},
            {"human_intervention_rate_interval", to_json(m.human_intervention_interval)},
            {"rewinds", m.rewinds},
            {"rewound_steps", m.rewound_steps},
            {"takeovers", m.takeovers}};
}

nlohmann::json to_json(const Analysis& a) {
    nlohmann::json truth_groups = nlohmann::json::array();
    for (const auto& m : a.truth_groups) truth_groups.push_back(to_json(m));
    nlohmann::json operator_groups = nlohmann::json::array();
    for (const auto& m : a.operator_groups) operator_groups.push_back(to_json(m));
    nlohmann::json operators = nlohmann::json::array();
    for (const auto& t : a.fleet.operators) {
        nlohmann::json busy = nlohmann::json::array();
        for (const auto& b : t.busy)
            busy.push_back({{"start_ns", b.start_ns}, {"end_ns", b.end_ns}, {"robot_id", b.robot_id}});
        operators.push_back({{"operator_id", t.operator_id},
                             {"busy_s", t.busy_s},
                             {"observed_s", t.observed_s},
                             {"occupancy", optional(t.occupancy)},
                             {"busy", busy}});
    }
    nlohmann::json thresholds = nlohmann::json::array();
    for (const auto& t : a.thresholds) {
        thresholds.push_back({{"task", t.task},
                              {"policy_version", t.policy_version},
                              {"detector", t.detector},
                              {"stamp_ns", t.stamp_ns},
                              {"delta", t.delta},
                              {"threshold", t.has_threshold ? nlohmann::json(t.threshold) : nlohmann::json(nullptr)},
                              {"calibration_count", t.calibration_count}});
    }
    nlohmann::json episodes = nlohmann::json::array();
    for (const auto& e : a.episodes) {
        nlohmann::json alerts = nlohmann::json::array();
        for (const auto& al : e.alerts) {
            alerts.push_back({{"detector", al.detector()},
                              {"step", al.step()},
                              {"segment", al.segment()},
                              {"index", al.index()},
                              {"threshold", al.threshold()},
                              {"rewind_step", al.rewind_step()}});
        }
        episodes.push_back({{"robot_id", e.id.robot_id},
                            {"task", e.id.task},
                            {"policy_version", e.id.policy_version},
                            {"episode", e.id.episode},
                            {"outcome", recording::outcome_name(e.outcome)},
                            {"truth", e.truth ? nlohmann::json{{"policy_would_succeed", e.truth->policy_would_succeed},
                                                               {"task_done", e.truth->task_done}}
                                              : nlohmann::json(nullptr)},
                            {"verdict", messages::verdict_name(e.verdict)},
                            {"verdict_source", e.verdict_source},
                            {"steps", e.steps.size()},
                            {"human_steps", e.human_steps()},
                            {"rewound_steps", e.rewound_steps},
                            {"takeovers", e.takeovers},
                            {"operators", e.operators},
                            {"alerts", alerts}});
    }
    return {{"files", a.files},
            {"warnings", a.warnings},
            {"undecodable_messages", a.undecodable},
            {"ground_truth", truth_groups},
            {"operator_labels", operator_groups},
            {"thresholds", thresholds},
            {"fleet",
             {{"episodes", a.fleet.episodes},
              {"steps", a.fleet.steps},
              {"human_steps", a.fleet.human_steps},
              {"human_intervention_rate", optional(a.fleet.human_intervention_rate)},
              {"human_intervention_rate_interval", to_json(a.fleet.human_intervention_interval)},
              {"rewinds", a.fleet.rewinds},
              {"rewound_steps", a.fleet.rewound_steps},
              {"takeovers", a.fleet.takeovers},
              {"requests", a.fleet.requests},
              {"served", a.fleet.served},
              {"unserved", a.fleet.unserved},
              {"queue_wait_ms", to_json(a.fleet.queue_wait_ms)},
              {"alert_latency_ms", to_json(a.fleet.alert_latency_ms)},
              {"index_latency_ms", to_json(a.fleet.index_latency_ms)},
              {"occupancy", optional(a.fleet.occupancy)},
              {"operators", operators},
              {"start_ns", a.fleet.start_ns},
              {"end_ns", a.fleet.end_ns}}},
            {"episodes", episodes}};
}

std::string render_table(const Analysis& a) {
    std::string out = fmt::format("{} file(s), {} episode(s)\n", a.files.size(), a.episodes.size());
    const auto table = [&](const std::vector<DetectionMetrics>& groups, const char* title) {
        out += fmt::format("\n{}\n", title);
        out += fmt::format("{:<12} {:<10} {:<8} {:>4} {:>4} {:>4} {:>19} {:>19} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}\n",
                           "task", "round", "detector", "eps", "fail", "ok", "TPR [95% CI]", "TNR [95% CI]", "acc",
                           "w.acc", "s.TNR", "SR", "final", "HIR");
        for (const auto& m : groups) {
            out += fmt::format(
                "{:<12} {:<10} {:<8} {:>4} {:>4} {:>4} {:>19} {:>19} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}\n", m.task,
                m.policy_version, m.detector, m.episodes, m.failures, m.successes, with_interval(m.tpr_interval()),
                with_interval(m.tnr_interval()), rate(m.accuracy), rate(m.weighted_accuracy), rate(m.sample_tnr),
                rate(m.success_rate), rate(m.final_success_rate), rate(m.human_intervention_rate));
        }
    };
    if (a.truth_groups.empty()) {
        out += "\nno ground truth in these recordings (a real fleet): only the operators' labels below\n";
    } else {
        table(a.truth_groups, "against the ground truth (the simulation: would the policy alone have finished?)");
    }
    table(a.operator_groups, "against the operators' labels (their verdicts and takeovers)");
    const auto& f = a.fleet;
    out += fmt::format(
        "\nqueue: {} request(s), {} served, {} unserved; wait p50 {:.1f} ms, p99 {:.1f} ms, max {:.1f} ms\n",
        f.requests, f.served, f.unserved, f.queue_wait_ms.p50, f.queue_wait_ms.p99, f.queue_wait_ms.max);
    out += fmt::format("alert latency (embedding -> alert): {} alert(s), p50 {:.2f} ms, p99 {:.2f} ms\n",
                       f.alert_latency_ms.count, f.alert_latency_ms.p50, f.alert_latency_ms.p99);
    out += fmt::format("index latency: {} evaluation(s), p50 {:.2f} ms, p99 {:.2f} ms\n", f.index_latency_ms.count,
                       f.index_latency_ms.p50, f.index_latency_ms.p99);
    out += fmt::format("operators: occupancy {}\n", rate(f.occupancy));
    for (const auto& t : f.operators) {
        out += fmt::format("  {:<16} busy {:.1f} s of {:.1f} s ({}), {} session(s)\n", t.operator_id, t.busy_s,
                           t.observed_s, rate(t.occupancy), t.busy.size());
    }
    for (const auto& w : a.warnings) out += fmt::format("warning: {}\n", w);
    return out;
}

}  // namespace armada::analysis
