// The HTML report: inline SVG plots drawn here, no scripts and no network.

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>

#include "armada/analysis/report.hpp"
#include "armada/analysis/svg.hpp"
#include "armada/messages/episodes.hpp"

namespace armada::analysis {

namespace {

using namespace svg;

// A rate over its 95 % interval, stacked so the table stays narrow.
std::string cell(const Estimate& e) {
    return e.value ? fmt::format("{:.3f}<br><small>[{:.2f}, {:.2f}]</small>", *e.value, e.low, e.high) : "&ndash;";
}

// The groups the report's plots of rounds read: the ground truth's where there is one.
const std::vector<DetectionMetrics>& primary_groups(const Analysis& a) {
    return a.truth_groups.empty() ? a.operator_groups : a.truth_groups;
}

std::string detection_table(const std::vector<DetectionMetrics>& groups) {
    std::string h =
        "<table><tr><th>task</th><th>round</th><th>detector</th>"
        "<th>episodes</th><th>failures</th><th>successes</th><th>TPR</th><th>TNR</th>"
        "<th>accuracy</th><th>weighted<br>accuracy</th><th>sample<br>TNR</th><th>policy<br>success rate</th>"
        "<th>final<br>success</th><th>human<br>intervention</th><th>rewinds</th><th>no<br>label</th></tr>\n";
    for (const auto& m : groups) {
        h += fmt::format(
            "<tr><td class=l>{}</td><td class=l>{}</td><td class=l>{}</td><td>{}</td><td>{}</td><td>{}</td>"
            "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
            "<td>{}</td></tr>\n",
            escape(m.task), escape(m.policy_version), escape(m.detector), m.episodes, m.failures, m.successes,
            cell(m.tpr_interval()), cell(m.tnr_interval()), cell(m.accuracy_interval),
            cell(m.weighted_accuracy_interval), cell(m.sample_tnr_interval), cell(m.success_rate_interval()),
            cell(m.final_success_rate_interval()), cell(m.human_intervention_interval), m.rewinds,
            m.discarded + m.unfinished + m.unlabelled);
    }
    return h + "</table>\n";
}

constexpr const char* intervals_note =
    "<p>Each rate over its 95 % interval: Wilson's for the shares of episodes (TPR, TNR, the success rates), the "
    "percentile bootstrap over episodes (2,000 resamples) for the accuracies and the rates over steps, whose steps "
    "within an episode are not independent.</p>\n";

double seconds_since(std::int64_t origin_ns, std::int64_t stamp_ns) {
    return std::max(0.0, static_cast<double>(stamp_ns - origin_ns) / 1e9);
}

// δ (left axis, 0-100) and Λ (right axis) of every calibration over the run: adaptive δ at work.
std::string threshold_plot(const Analysis& a) {
    std::map<std::string, std::vector<const ThresholdPoint*>> series;
    double highest = 1e-9;
    for (const auto& t : a.thresholds) {
        series[t.task + " " + t.policy_version + " " + t.detector].push_back(&t);
        if (t.has_threshold) highest = std::max(highest, t.threshold);
    }
    if (series.empty()) return "<p>No ThresholdState in the recording: no detector service ran.</p>\n";
    const std::int64_t origin = a.fleet.start_ns != 0 ? a.fleet.start_ns : a.thresholds.front().stamp_ns;
    Frame f{1000, 270};
    f.right = 330;
    f.x0 = 0;
    f.fit_x(std::max(1.0, seconds_since(origin, std::max(a.fleet.end_ns, a.thresholds.back().stamp_ns))), 8);
    f.y0 = 0;
    f.y1 = 100;
    // Λ's axis on the right, scaled onto δ's.
    const auto lambda_ticks = nice_ticks(0, highest > 1e-6 ? highest * 1.05 : 1.0, 4);
    const double lambda_top = lambda_ticks.back();
    const double scale = 100.0 / lambda_top;
    std::string s = f.open("Adaptive δ (solid, left axis) and the threshold Λ (dashed, right axis) over the run") +
                    f.y_axis(4) + f.x_axis(8) + f.y_label("δ (percentile of the calibration)");
    for (const double v : lambda_ticks) {
        s += fmt::format(R"(<text x="{}" y="{:.1f}" font-size="10">{}</text>)", f.width - f.right + 4,
                         f.y(v * scale) + 3, tick_label(v, lambda_ticks.size() > 1 ? lambda_ticks[1] : 1.0));
    }
    s += fmt::format(R"(<text x="{}" y="{}" font-size="10">Λ</text>)", f.width - f.right + 4, f.top - 6);
    std::vector<LegendEntry> entries{{"δ", "#555", Mark::line}, {"Λ", "#555", Mark::dashed}};
    int colour = 0;
    for (const auto& [name, points] : series) {
        std::vector<std::pair<double, double>> delta, threshold;
        for (const auto* p : points) {
            const double x = f.x(seconds_since(origin, p->stamp_ns));
            // Steps: a value holds until the next one.
            if (!delta.empty()) delta.emplace_back(x, delta.back().second);
            delta.emplace_back(x, f.y(p->delta));
            if (p->has_threshold) {
                if (!threshold.empty()) threshold.emplace_back(x, threshold.back().second);
                threshold.emplace_back(x, f.y(p->threshold * scale));
            }
        }
        // The last value holds to the end of the run.
        const double end = f.x(seconds_since(origin, std::max(a.fleet.end_ns, points.back()->stamp_ns)));
        for (auto* line : {&delta, &threshold}) {
            if (!line->empty()) line->emplace_back(end, line->back().second);
        }
        const char* c = palette[colour % 7];
        s += polyline(delta, fmt::format(R"(stroke="{}" stroke-width="2")", c));
        s += polyline(threshold, fmt::format(R"(stroke="{}" stroke-width="1.5" stroke-dasharray="5,3")", c));
        entries.push_back(
            {fmt::format("{} (δ {:.1f} → {:.1f})", name, points.front()->delta, points.back()->delta), c, Mark::box});
        ++colour;
    }
    s += legend(entries, f.width - f.right + 44, f.top + 12);
    return s + f.x_label("seconds since the recording started") + "</svg>\n";
}

// Robots on the occupancy timeline: none of the curve, alert and rewind colours.
constexpr const char* robot_palette[] = {"#9467bd", "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f", "#bcbd22"};

struct RoundPoint {
    const DetectionMetrics* metrics;
    Estimate success, intervention;
};

// The policy's success rate and the human intervention rate per task and
// round, each with its interval. One round: the tasks side by side; more:
// a line per task across the rounds.
std::string rounds_plot(const Analysis& a) {
    std::map<std::string, std::vector<RoundPoint>> by_task;
    for (const auto& m : primary_groups(a)) {
        auto& rounds = by_task[m.task];
        if (rounds.empty() || rounds.back().metrics->policy_version != m.policy_version) {
            rounds.push_back({&m, m.success_rate_interval(), m.human_intervention_interval});
        }
    }
    if (by_task.empty()) return "";
    std::size_t most = 1;
    for (const auto& [task, rounds] : by_task) most = std::max(most, rounds.size());
    const bool one_round = most == 1;
    Frame f{one_round ? 520.0 : 640.0, 270};
    f.right = 190;
    f.x0 = -0.5;
    f.x1 = one_round ? static_cast<double>(by_task.size()) - 0.5 : static_cast<double>(most) - 0.5;
    f.y0 = 0;
    f.y1 = 1;
    std::string s =
        f.open(one_round ? "Policy success rate and human intervention rate, one round"
                         : "Policy success rate (solid) and human intervention rate (dashed) across rounds") +
        f.y_axis(4) + f.y_label("rate");
    const char* success_colour = palette[0];
    const char* intervention_colour = palette[4];
    std::vector<LegendEntry> entries;
    const auto mark = [&](double x, const Estimate& e, const char* colour, bool filled) {
        if (!e.value) return std::string();
        return f.whisker(x, e.low, e.high, colour) +
               fmt::format(R"(<circle cx="{:.1f}" cy="{:.1f}" r="3.5" fill="{}" stroke="{}"/>)", x, f.y(*e.value),
                           filled ? colour : "white", colour);
    };
    int index = 0;
    for (const auto& [task, rounds] : by_task) {
        if (one_round) {
            const auto& r = rounds.front();
            s += mark(f.x(index - 0.12), r.success, success_colour, true);
            s += mark(f.x(index + 0.12), r.intervention, intervention_colour, false);
            s += f.x_category(index, fmt::format("{} ({} ep.)", task, r.metrics->episodes));
        } else {
            const char* c = palette[index % 7];
            // Tasks a little apart, so their whiskers do not hide each other.
            const double offset = (index - static_cast<double>(by_task.size() - 1) / 2) * 0.06;
            std::vector<std::pair<double, double>> success, intervention;
            for (std::size_t i = 0; i < rounds.size(); ++i) {
                const double x = f.x(static_cast<double>(i) + offset);
                if (rounds[i].success.value) success.emplace_back(x, f.y(*rounds[i].success.value));
                if (rounds[i].intervention.value) intervention.emplace_back(x, f.y(*rounds[i].intervention.value));
                s += mark(x, rounds[i].success, c, true) + mark(x, rounds[i].intervention, c, false);
            }
            s += polyline(success, fmt::format(R"(stroke="{}" stroke-width="2")", c));
            s += polyline(intervention, fmt::format(R"(stroke="{}" stroke-width="2" stroke-dasharray="5,3")", c));
            entries.push_back({task, c, Mark::box});
        }
        ++index;
    }
    if (one_round) {
        entries = {{"policy success rate", success_colour, Mark::dot},
                   {"human intervention rate", intervention_colour, Mark::hollow_dot}};
    } else {
        // The round names of the task with the most rounds.
        for (const auto& [task, rounds] : by_task) {
            if (rounds.size() != most) continue;
            for (std::size_t i = 0; i < rounds.size(); ++i) {
                s += f.x_category(static_cast<double>(i), rounds[i].metrics->policy_version);
            }
            break;
        }
        entries.push_back({"policy success rate", "#555", Mark::dot});
        entries.push_back({"human intervention rate", "#555", Mark::hollow_dot});
    }
    entries.push_back({"95 % interval", "#555", Mark::line});
    s += legend(entries, f.width - f.right + 10, f.top + 12);
    return s + f.x_label(one_round ? "task (episodes with a label)" : "round (policy version)") + "</svg>";
}

std::string occupancy_plot(const Analysis& a) {
    const auto& fleet = a.fleet;
    const double row = 22;
    Frame f{1000, 64 + row * static_cast<double>(std::max<std::size_t>(fleet.operators.size(), 1))};
    f.left = 110;
    f.right = 130;
    f.x0 = 0;
    f.fit_x(std::max(1.0, static_cast<double>(fleet.end_ns - fleet.start_ns) / 1e9), 8);
    f.y0 = 0;
    f.y1 = static_cast<double>(std::max<std::size_t>(fleet.operators.size(), 1));
    std::string s = f.open("Operator occupancy over time (busy with a robot)") + f.x_axis(8);
    std::map<std::string, int> robot_colour;
    for (std::size_t i = 0; i < fleet.operators.size(); ++i) {
        const auto& t = fleet.operators[i];
        const double y = f.y(static_cast<double>(i) + 1) + 3;
        s += fmt::format(R"(<text x="{}" y="{}" font-size="11" text-anchor="end">{} ({})</text>)", f.left - 4,
                         y + row / 2, escape(t.operator_id),
                         t.occupancy ? fmt::format("{:.0f}%", *t.occupancy * 100) : "-");
        for (const auto& b : t.busy) {
            const int c = robot_colour.try_emplace(b.robot_id, static_cast<int>(robot_colour.size())).first->second;
            const double x0 = f.x(static_cast<double>(b.start_ns - fleet.start_ns) / 1e9);
            const double x1 = f.x(static_cast<double>(b.end_ns - fleet.start_ns) / 1e9);
            s += fmt::format(
                R"(<rect x="{:.1f}" y="{:.1f}" width="{:.1f}" height="{}" fill="{}"><title>{}</title></rect>)", x0, y,
                std::max(1.0, x1 - x0), row - 6, robot_palette[c % 6], escape(b.robot_id));
        }
    }
    std::vector<LegendEntry> robots;
    for (const auto& [robot, c] : robot_colour) robots.push_back({robot, robot_palette[c % 6], Mark::box});
    if (robots.empty()) robots.push_back({"no session", "#bbb", Mark::box});
    s += legend(robots, f.width - f.right + 10, f.top + 12);
    return s + f.x_label("seconds since the recording started") + "</svg>";
}

// What the marks of the FLOAT curves mean, once above them.
std::string episode_legend() {
    Frame f{1000, 24};
    std::string s =
        fmt::format(R"(<svg xmlns="http://www.w3.org/2000/svg" width="{0}" height="{1}" viewBox="0 0 {0} {1}">)",
                    f.width, f.height);
    const std::vector<LegendEntry> entries{{"λ, the FLOAT index", "#1f77b4", Mark::line},
                                           {"λ before a rewind", "#a5c8e1", Mark::line},
                                           {"Λ, the threshold", "#555", Mark::dashed},
                                           {"alert", "#d62728", Mark::dot},
                                           {"rewind target", "#2ca02c", Mark::dashed}};
    for (std::size_t i = 0; i < entries.size(); ++i) s += legend({entries[i]}, 8 + 170 * static_cast<double>(i), 16);
    return s + "</svg>\n";
}

// The detector whose curve an episode plot shows: the one that alerted, else the first.
std::string shown_detector(const recording::EpisodeTrace& e) {
    if (!e.alerts.empty()) return e.alerts.front().detector().to_string();
    return e.indices.empty() ? std::string() : e.indices.begin()->first;
}

std::string episode_plot(const recording::EpisodeTrace& e) {
    const std::string detector = shown_detector(e);
    const auto& points = e.indices.at(detector);
    Frame f{300, 160};
    f.left = 36;
    f.title_size = 9.5;
    f.x0 = 0;
    f.y0 = 0;
    double last_step = 1, highest = 1e-9;
    for (const auto& p : points) {
        last_step = std::max(last_step, static_cast<double>(p.step));
        highest = std::max({highest, p.index, p.has_threshold ? p.threshold : 0.0});
    }
    f.fit_x(last_step, 4);
    f.fit_y(highest * 1.05, 3);
    const std::string truth = !e.truth ? "" : e.truth->policy_would_succeed ? " · truth: fine" : " · truth: failing";
    const std::string title = fmt::format("{} #{} {} · {}{}", e.id.robot_id, e.id.episode, e.id.policy_version,
                                          messages::verdict_name(e.verdict), truth);
    std::string s = f.open(title) + f.y_axis(3) + f.x_axis(4);
    std::map<std::uint32_t, std::vector<std::pair<double, double>>> curves, thresholds;  // per segment
    for (const auto& p : points) {
        curves[p.segment].emplace_back(f.x(p.step), f.y(p.index));
        if (p.has_threshold) thresholds[p.segment].emplace_back(f.x(p.step), f.y(p.threshold));
    }
    const std::uint32_t last = curves.empty() ? 0 : curves.rbegin()->first;
    for (const auto& [segment, curve] : curves) {
        s += polyline(curve,
                      fmt::format(R"(stroke="#1f77b4" stroke-width="1.5" opacity="{}")", segment == last ? 1.0 : 0.4));
    }
    for (const auto& [segment, threshold] : thresholds) {
        s += polyline(threshold, R"(stroke="#555" stroke-width="1" stroke-dasharray="4,3")");
    }
    for (const auto& a : e.alerts) {
        const double xr = f.x(a.rewind_step());
        s += fmt::format(
            R"(<line x1="{0:.1f}" x2="{0:.1f}" y1="{1}" y2="{2}" stroke="#2ca02c" stroke-dasharray="3,2"/>)", xr, f.top,
            f.height - f.bottom);
        s += fmt::format(
            R"(<circle cx="{:.1f}" cy="{:.1f}" r="4" fill="#d62728"><title>alert at {} (rewind to {})</title></circle>)",
            f.x(a.step()), f.y(a.index()), a.step(), a.rewind_step());
    }
    s += f.x_label(fmt::format("step ({}, {} human)", detector, e.human_steps()));
    return s + "</svg>";
}

}  // namespace

std::string render_html(const Analysis& a, const HtmlOptions& options) {
    std::string h = page_start(options.title);
    h += fmt::format("<p>{} recording file(s), {} episode(s), from {} robot(s).</p>\n", a.files.size(),
                     a.episodes.size(), [&] {
                         std::set<std::string> robots;
                         for (const auto& e : a.episodes) robots.insert(e.id.robot_id);
                         return robots.size();
                     }());
    for (const auto& w : a.warnings) h += "<p class=\"warn\">" + escape(w) + "</p>\n";

    h += "<h2>Failure detection per task and round</h2>\n";
    if (a.truth_groups.empty()) {
        h += "<p class=\"warn\">No ground truth in these recordings (a real fleet): the figures are the operators' "
             "labels only.</p>\n";
    } else {
        h += "<h3>Against the ground truth</h3>\n<p>The simulation's answer to \"would the policy alone have "
             "finished?\" "
             "(at the first alert, it played the policy on; without one, the episode itself). Final success: the task "
             "done in the end.</p>\n" +
             std::string(intervals_note) + detection_table(a.truth_groups);
    }
    h += "<h3>Against the operators' labels</h3>\n<p>What the people said: a takeover not called a false alarm, or a "
         "failure or missed-failure verdict, marks a policy failure. This is all a real fleet has.</p>\n" +
         (a.truth_groups.empty() ? std::string(intervals_note) : std::string()) + detection_table(a.operator_groups);
    h += rounds_plot(a) + "\n<h2>Calibration</h2>\n" + threshold_plot(a);

    const auto& f = a.fleet;
    h += "<h2>Fleet</h2>\n<table><tr><th>measure</th><th>count</th><th>p50</th><th>p90</th><th>p99</th><th>max</th></"
         "tr>\n";
    for (const auto& [name, d] :
         {std::pair{"queue wait (ms)", f.queue_wait_ms}, std::pair{"alert latency (ms)", f.alert_latency_ms},
          std::pair{"index latency (ms)", f.index_latency_ms}}) {
        h += fmt::format(
            "<tr><td class=l>{}</td><td>{}</td><td>{:.2f}</td><td>{:.2f}</td><td>{:.2f}</td><td>{:.2f}</td></tr>\n",
            name, d.count, d.p50, d.p90, d.p99, d.max);
    }
    h += fmt::format("</table><p>{} request(s), {} served, {} unserved; operator occupancy {}.</p>\n", f.requests,
                     f.served, f.unserved, f.occupancy ? fmt::format("{:.3f}", *f.occupancy) : "&ndash;");
    h += occupancy_plot(a) + "\n";

    h += "<h2>FLOAT curves</h2>\n<p>Each episode's index per step against its threshold; a rewind starts a new "
         "segment and fades the one before.</p>\n" +
         episode_legend() + "<div class=grid>\n";
    std::size_t drawn = 0, skipped = 0;
    for (const auto& e : a.episodes) {
        if (shown_detector(e).empty()) continue;
        if (drawn < options.max_episode_plots) {
            h += episode_plot(e) + "\n";
            ++drawn;
        } else {
            ++skipped;
        }
    }
    h += "</div>\n";
    if (skipped > 0) h += fmt::format("<p>{} more episode(s) not drawn (see the JSON output).</p>\n", skipped);
    return h + "</body></html>\n";
}

}  // namespace armada::analysis
