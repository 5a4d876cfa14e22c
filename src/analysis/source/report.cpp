#include "armada/analysis/report.hpp"

#include <fmt/format.h>

#include "armada/dds/episodes.hpp"

namespace armada::analysis {

namespace {

nlohmann::json optional(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

nlohmann::json to_json(const Distribution& d) {
    return {{"count", d.count}, {"p50", d.p50}, {"p90", d.p90}, {"p99", d.p99}, {"max", d.max}, {"mean", d.mean}};
}

std::string rate(const std::optional<double>& v) { return v ? fmt::format("{:.3f}", *v) : "-"; }

}  // namespace

nlohmann::json to_json(const Analysis& a) {
    nlohmann::json groups = nlohmann::json::array();
    for (const auto& m : a.groups) {
        groups.push_back({{"task", m.task},
                          {"policy_version", m.policy_version},
                          {"detector", m.detector},
                          {"episodes", m.episodes},
                          {"successes", m.successes},
                          {"failures", m.failures},
                          {"true_positives", m.true_positives},
                          {"false_negatives", m.false_negatives},
                          {"false_positives", m.false_positives},
                          {"true_negatives", m.true_negatives},
                          {"discarded", m.discarded},
                          {"unfinished", m.unfinished},
                          {"tpr", optional(m.tpr)},
                          {"tnr", optional(m.tnr)},
                          {"accuracy", optional(m.accuracy)},
                          {"weighted_accuracy", optional(m.weighted_accuracy)},
                          {"success_rate", optional(m.success_rate)},
                          {"sample_tnr", optional(m.sample_tnr)},
                          {"negative_steps", m.negative_steps},
                          {"true_negative_steps", m.true_negative_steps},
                          {"final_success_rate", optional(m.final_success_rate)},
                          {"steps", m.steps},
                          {"human_steps", m.human_steps},
                          {"human_intervention_rate", optional(m.human_intervention_rate)},
                          {"rewinds", m.rewinds},
                          {"rewound_steps", m.rewound_steps},
                          {"takeovers", m.takeovers}});
    }
    nlohmann::json operators = nlohmann::json::array();
    for (const auto& t : a.fleet.operators) {
        nlohmann::json busy = nlohmann::json::array();
        for (const auto& b : t.busy) busy.push_back({{"start_ns", b.start_ns}, {"end_ns", b.end_ns}, {"robot_id", b.robot_id}});
        operators.push_back({{"operator_id", t.operator_id},
                             {"busy_s", t.busy_s},
                             {"observed_s", t.observed_s},
                             {"occupancy", optional(t.occupancy)},
                             {"busy", busy}});
    }
    nlohmann::json episodes = nlohmann::json::array();
    for (const auto& e : a.episodes) {
        nlohmann::json alerts = nlohmann::json::array();
        for (const auto& al : e.alerts) {
            alerts.push_back({{"detector", al.detector()}, {"step", al.step()}, {"segment", al.segment()},
                              {"index", al.index()}, {"threshold", al.threshold()}, {"rewind_step", al.rewind_step()}});
        }
        episodes.push_back({{"robot_id", e.id.robot_id},
                            {"task", e.id.task},
                            {"policy_version", e.id.policy_version},
                            {"episode", e.id.episode},
                            {"outcome", recording::outcome_name(e.outcome)},
                            {"verdict", dds::verdict_name(e.verdict)},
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
            {"groups", groups},
            {"fleet",
             {{"requests", a.fleet.requests},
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
    std::string out = fmt::format("{} file(s), {} episode(s)\n\n", a.files.size(), a.episodes.size());
    out += fmt::format("{:<12} {:<10} {:<8} {:>4} {:>4} {:>4} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}\n",
                       "task", "round", "detector", "eps", "fail", "ok", "TPR", "TNR", "acc", "w.acc", "s.TNR", "SR",
                       "final", "HIR");
    for (const auto& m : a.groups) {
        out += fmt::format("{:<12} {:<10} {:<8} {:>4} {:>4} {:>4} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}\n",
                           m.task, m.policy_version, m.detector, m.episodes, m.failures, m.successes, rate(m.tpr),
                           rate(m.tnr), rate(m.accuracy), rate(m.weighted_accuracy), rate(m.sample_tnr),
                           rate(m.success_rate), rate(m.final_success_rate), rate(m.human_intervention_rate));
    }
    const auto& f = a.fleet;
    out += fmt::format("\nqueue: {} request(s), {} served, {} unserved; wait p50 {:.1f} ms, p99 {:.1f} ms, max {:.1f} ms\n",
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
