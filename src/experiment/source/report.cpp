// The experiment's HTML report: the paper's figures as inline SVG and the
// numbers behind them, self-contained like the deployment report.

#include <fmt/format.h>

#include <map>
#include <set>

#include "armada/analysis/svg.hpp"
#include "armada/experiment/adaptation.hpp"

namespace armada::experiment {

namespace {

using namespace analysis::svg;

std::optional<double> number(const nlohmann::json& j, const char* key) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return std::nullopt;
    return j[key].get<double>();
}

std::string fixed(const std::optional<double>& v, const char* format = "{:.3f}") {
    return v ? fmt::format(fmt::runtime(format), *v) : "&ndash;";
}

struct Series {
    std::string label;
    std::vector<std::pair<int, double>> points;       // round, value
    std::vector<std::pair<double, double>> whiskers;  // low, high per point (empty: none)
};

std::string line_plot(const std::string& title, const std::vector<Series>& series, int rounds, double y_max) {
    Frame f{380, 250};
    f.x0 = 0.6;
    f.x1 = rounds + 0.4;
    f.y0 = 0;
    f.y1 = y_max;
    f.right = 90;
    std::string s = f.open(title) + f.y_axis(4);
    for (int r = 1; r <= rounds; ++r) s += f.x_category(r, std::to_string(r));
    std::vector<LegendEntry> entries;
    for (std::size_t k = 0; k < series.size(); ++k) {
        const char* c = palette[k % 7];
        std::vector<std::pair<double, double>> points;
        for (std::size_t i = 0; i < series[k].points.size(); ++i) {
            const auto [round, value] = series[k].points[i];
            // A little apart, so whiskers do not hide each other.
            const double x = f.x(round + (static_cast<double>(k) - static_cast<double>(series.size() - 1) / 2) * 0.06);
            points.emplace_back(x, f.y(value));
            if (i < series[k].whiskers.size()) {
                const auto [low, high] = series[k].whiskers[i];
                s += f.whisker(x, low, high, c);
            }
            s += fmt::format(R"(<circle cx="{:.1f}" cy="{:.1f}" r="3" fill="{}"/>)", x, f.y(value), c);
        }
        s += polyline(points, fmt::format(R"(stroke="{}" stroke-width="2")", c));
        entries.push_back({series[k].label, c, Mark::line});
    }
    entries.push_back({"95 % CI", "#555", Mark::line});
    s += legend(entries, f.width - f.right + 6, f.top + 12);
    return s + f.x_label("round") + "</svg>";
}

std::string bar_plot(const std::string& title, const std::vector<Series>& series, int rounds) {
    double most = 1e-9;
    for (const auto& s : series) {
        for (const auto& [r, v] : s.points) most = std::max(most, v);
    }
    Frame f{380, 250};
    f.x0 = 0.5;
    f.x1 = rounds + 0.5;
    f.y0 = 0;
    f.fit_y(std::max(most * 1.05, 1.0), 4);  // all zero: still an axis of whole numbers
    f.right = 90;
    std::string s = f.open(title) + f.y_axis(4);
    const double slot = (f.x(1.5) - f.x(0.5)) * 0.8 / static_cast<double>(std::max<std::size_t>(series.size(), 1));
    for (int r = 1; r <= rounds; ++r) s += f.x_category(r, std::to_string(r));
    std::vector<LegendEntry> entries;
    for (std::size_t k = 0; k < series.size(); ++k) {
        const char* c = palette[k % 7];
        for (const auto& [round, value] : series[k].points) {
            const double x = f.x(round) - slot * static_cast<double>(series.size()) / 2 + slot * static_cast<double>(k);
            s += fmt::format(R"(<rect x="{:.1f}" y="{:.1f}" width="{:.1f}" height="{:.1f}" fill="{}"/>)", x, f.y(value),
                             slot * 0.9, f.y(0) - f.y(value), c);
        }
        entries.push_back({series[k].label, c, Mark::box});
    }
    s += legend(entries, f.width - f.right + 6, f.top + 12);
    return s + f.x_label("deployment round") + "</svg>";
}

// A rate with its interval, as to_json(Estimate) wrote it; null: undefined.
std::string estimate_cell(const nlohmann::json& estimate) {
    if (!estimate.is_object()) return "&ndash;";
    return fmt::format("{:.3f}<br><small>[{:.2f}, {:.2f}]</small>", estimate["value"].get<double>(),
                       estimate["low"].get<double>(), estimate["high"].get<double>());
}

// A deployment summary's rate `key` with its interval (`key`_interval).
std::string interval_cell(const nlohmann::json& summary, const std::string& key) {
    return estimate_cell(summary.is_object() ? summary.value(key + "_interval", nlohmann::json()) : nlohmann::json());
}

// What the live detector did in each round, by both kinds of label, and where adaptive δ went.
std::string live_detection_table(const AdaptationStudy& study) {
    std::string h =
        "<h2>Live detection in the deployments</h2>\n<p>Against the ground truth (the simulation: would the "
        "policy alone have finished?) and against what the operators said (their takeovers and verdicts; "
        "all a real fleet has). 95 % intervals: Wilson's for TPR and TNR, the percentile bootstrap over episodes for "
        "the "
        "accuracy.</p>\n<table><tr><th>arm</th><th>task</th><th>round</th>"
        "<th>labelled</th><th>TPR (truth)</th><th>TNR (truth)</th><th>accuracy (truth)</th>"
        "<th>TPR (operators)</th><th>TNR (operators)</th><th>δ first → last</th></tr>\n";
    for (const auto& r : study.rounds) {
        const auto& d = r.deployment;
        const auto operators = d.value("operator_labels", nlohmann::json());
        // The round's own policy version (earlier versions' calibrations are recorded too).
        std::string deltas;
        const auto calibrations = d.value("calibrations", nlohmann::json::object());
        const std::string own = r.task + "/" + r.policy_version + "/";
        for (const auto& [key, c] : calibrations.items()) {
            if (key.rfind(own, 0) != 0) continue;
            deltas += fmt::format("{}{:.1f} → {:.1f}", deltas.empty() ? "" : ", ", c["delta_first"].get<double>(),
                                  c["delta_last"].get<double>());
        }
        h += fmt::format(
            "<tr><td class=l>{}</td><td class=l>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
            "<td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(r.arm), escape(r.task), r.round, fixed(number(d, "episodes"), "{:.0f}"), interval_cell(d, "tpr"),
            interval_cell(d, "tnr"), interval_cell(d, "accuracy"), interval_cell(operators, "tpr"),
            interval_cell(operators, "tnr"), deltas.empty() ? "&ndash;" : deltas);
    }
    return h + "</table>\n";
}

std::string detection_table(const nlohmann::json& detection) {
    if (!detection.is_object() || !detection.contains("tasks")) return "";
    std::string h =
        "<h2>Failure detection (simulated rollouts, 95 % intervals)</h2>\n<table><tr><th>task</th><th>detector</th>"
        "<th>TPR</th><th>TNR</th><th>accuracy</th><th>weighted acc.</th><th>sample TNR</th></tr>\n";
    for (const auto& t : detection["tasks"]) {
        for (const auto& d : t["detectors"]) {
            h += fmt::format(
                "<tr><td class=l>{}</td><td "
                "class=l>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                escape(t["task"].get<std::string>()), escape(d["detector"].get<std::string>()), estimate_cell(d["tpr"]),
                estimate_cell(d["tnr"]), estimate_cell(d["accuracy"]), estimate_cell(d["weighted_accuracy"]),
                estimate_cell(d["sample_tnr"]));
        }
    }
    return h + "</table>\n";
}

}  // namespace

std::string render_html(const AdaptationStudy& study, const nlohmann::json& detection) {
    const int rounds = study.options.rounds;
    std::string h = analysis::svg::page_start("armada experiment");
    std::set<std::string> tasks;
    for (const auto& r : study.rounds) tasks.insert(r.task);
    if (!study.rounds.empty()) {
        const auto& o = study.options;
        h += "<h2>Deployment and post-training over rounds</h2>\n<p>" +
             (o.policy == "learned"
                  ? fmt::format(
                        "The learned visuomotor policy, fine-tuned from the previous version's weights every round "
                        "({} epochs on its data plus the round's); FLOAT watches its latent.",
                        o.fine_tune_epochs)
                  : std::string(
                        "Nearest-neighbour cloning over object positions, post-trained by holding the new samples; "
                        "FLOAT watches random-feature embeddings.")) +
             (o.engine == sim::Engine::mujoco ? " The world: MuJoCo (a 6-joint arm, physics contact, rendered cameras)."
                                              : " The world: the planar rule-based simulation.") +
             "</p>\n<div class=grid>\n";
        for (const auto& task : tasks) {
            std::map<std::string, Series> sr, hir, busy, human;
            for (const auto& r : study.rounds) {
                if (r.task != task) continue;
                const auto& e = r.evaluation_success_rate;
                if (e.value) {
                    sr[r.arm].label = r.arm;
                    sr[r.arm].points.emplace_back(r.round, *e.value);
                    sr[r.arm].whiskers.emplace_back(e.low, e.high);
                }
                if (const auto rate = number(r.deployment, "intervention_rate")) {
                    hir[r.arm].label = r.arm;
                    hir[r.arm].points.emplace_back(r.round, *rate);
                    const auto interval = r.deployment.value("intervention_rate_interval", nlohmann::json());
                    if (interval.is_object()) {
                        hir[r.arm].whiskers.emplace_back(interval["low"].get<double>(), interval["high"].get<double>());
                    }
                }
                if (r.arm == "armada" || r.arm == "single") {
                    const std::string label =
                        r.arm == "armada" ? fmt::format("{} robots", study.options.robots) : "1 robot";
                    if (const auto b = number(r.deployment, "operator_busy_s")) {
                        busy[r.arm].label = label;
                        busy[r.arm].points.emplace_back(r.round, *b);
                    }
                }
            }
            const auto values = [](const std::map<std::string, Series>& m) {
                std::vector<Series> v;
                for (const auto& [arm, s] : m) v.push_back(s);
                return v;
            };
            h += line_plot(task + ": policy success rate (offline)", values(sr), rounds, 1.0);
            h += line_plot(task + ": human intervention rate", values(hir), rounds, 1.0);
            if (!busy.empty()) h += bar_plot(task + ": human intervention time (s)", values(busy), rounds);
        }
        h += "</div>\n<p>Each rate over its 95 % interval: Wilson's for shares of episodes, the percentile bootstrap "
             "over episodes for the human intervention rate (a share of steps) and the accuracy.</p>\n"
             "<table><tr><th>arm</th><th>task</th><th>round</th><th>policy SR<br>(offline)</th>"
             "<th>episodes</th><th>final SR</th><th>policy-alone SR<br>(deployed)</th><th>human<br>intervention "
             "rate</th>"
             "<th>human time (s)</th><th>human steps</th><th>takeovers</th><th>rewinds</th><th>duration (s)</th>"
             "<th>training samples</th></tr>\n";
        for (const auto& r : study.rounds) {
            const auto& d = r.deployment;
            const auto& e = r.evaluation_success_rate;
            h += fmt::format(
                "<tr><td class=l>{}</td><td class=l>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
                "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                escape(r.arm), escape(r.task), r.round, estimate_cell(to_json(e)),
                fixed(number(d, "episodes"), "{:.0f}"), interval_cell(d, "success_rate"),
                interval_cell(d, "policy_success_rate"), interval_cell(d, "intervention_rate"),
                fixed(number(d, "operator_busy_s"), "{:.1f}"), fixed(number(d, "human_steps"), "{:.0f}"),
                fixed(number(d, "takeovers"), "{:.0f}"), fixed(number(d, "rewinds"), "{:.0f}"),
                fixed(number(d, "duration_s"), "{:.0f}"), r.training_samples);
        }
        h += "</table>\n<p>Final and policy-alone success rates of the deployments are against the ground truth (the "
             "task done; would the policy alone have finished), as their summaries' <code>labels</code> say.</p>\n" +
             live_detection_table(study);
    }
    h += detection_table(detection);
    return h + "</body></html>\n";
}

}  // namespace armada::experiment
