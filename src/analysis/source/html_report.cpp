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

std::string cell(const std::optional<double>& v) {
    return v ? fmt::format("{:.3f}", *v) : "&ndash;";
}

std::string cell(const Estimate& e) {
    return e.value ? fmt::format("{:.3f} <small>[{:.2f}, {:.2f}]</small>", *e.value, e.low, e.high) : "&ndash;";
}

// The groups the report's plots of rounds read: the ground truth's where there is one.
const std::vector<DetectionMetrics>& primary_groups(const Analysis& a) {
    return a.truth_groups.empty() ? a.operator_groups : a.truth_groups;
}

std::string detection_table(const std::vector<DetectionMetrics>& groups) {
    std::string h =
        "<table><tr><th>task</th><th>round</th><th>detector</th>"
        "<th>episodes</th><th>failures</th><th>successes</th><th>TPR [95 % CI]</th><th>TNR [95 % CI]</th>"
        "<th>accuracy</th><th>weighted acc.</th><th>sample TNR</th><th>policy success rate [95 % CI]</th>"
        "<th>final success</th><th>human intervention</th><th>rewinds</th><th>no label</th></tr>\n";
    for (const auto& m : groups) {
        h += fmt::format(
            "<tr><td class=l>{}</td><td class=l>{}</td><td class=l>{}</td><td>{}</td><td>{}</td><td>{}</td>"
            "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
            "<td>{}</td></tr>\n",
            escape(m.task), escape(m.policy_version), escape(m.detector), m.episodes, m.failures, m.successes,
            cell(m.tpr_interval()), cell(m.tnr_interval()), cell(m.accuracy), cell(m.weighted_accuracy),
            cell(m.sample_tnr), cell(m.success_rate_interval()), cell(m.final_success_rate),
            cell(m.human_intervention_rate), m.rewinds, m.discarded + m.unfinished + m.unlabelled);
    }
    return h + "</table>\n";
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
    Frame f{1000, 260};
    f.right = 320;
    f.x0 = 0;
    f.x1 = std::max(1.0, static_cast<double>(std::max(a.fleet.end_ns, a.thresholds.back().stamp_ns) - origin) / 1e9);
    f.y0 = 0;
    f.y1 = 100;
    std::string s = f.open("Adaptive δ (solid, left axis) and the threshold Λ (dashed, right axis) over the run") +
                    f.y_ticks(4, "{:.0f}");
    const double scale = 100.0 / (highest * 1.1);
    for (int i = 0; i <= 4; ++i) {
        const double v = highest * 1.1 * i / 4;
        s += fmt::format(R"(<text x="{}" y="{}" font-size="10">{:.3g}</text>)", f.width - f.right + 4,
                         f.y(v * scale) + 3, v);
    }
    int colour = 0;
    for (const auto& [name, points] : series) {
        std::vector<std::pair<double, double>> delta, threshold;
        for (const auto* p : points) {
            const double x = f.x(std::max(0.0, static_cast<double>(p->stamp_ns - origin) / 1e9));
            // Steps: a value holds until the next one.
            if (!delta.empty()) delta.emplace_back(x, delta.back().second);
            delta.emplace_back(x, f.y(p->delta));
            if (p->has_threshold) {
                if (!threshold.empty()) threshold.emplace_back(x, threshold.back().second);
                threshold.emplace_back(x, f.y(p->threshold * scale));
            }
        }
        // The last value holds to the end of the run.
        for (auto* line : {&delta, &threshold}) {
            if (!line->empty()) line->emplace_back(f.x(f.x1), line->back().second);
        }
        const char* c = palette[colour % 7];
        s += polyline(delta, fmt::format(R"(stroke="{}" stroke-width="2")", c));
        s += polyline(threshold, fmt::format(R"(stroke="{}" stroke-width="1.5" stroke-dasharray="5,3")", c));
        s += fmt::format(R"(<text x="{}" y="{}" font-size="11" fill="{}">{} (δ {:.1f} → {:.1f})</text>)",
                         f.width - f.right + 44, f.top + 14 + 14 * colour, c, escape(name), points.front()->delta,
                         points.back()->delta);
        ++colour;
    }
    for (int i = 0; i <= 5; ++i) {
        const double v = f.x1 * i / 5;
        s += fmt::format(R"(<text x="{}" y="{}" font-size="10" text-anchor="middle">{:.0f}</text>)", f.x(v),
                         f.height - f.bottom + 12, v);
    }
    return s + f.x_label("seconds since the recording started") + "</svg>\n";
}

// Robots on the occupancy timeline: none of the curve, alert and rewind colours.
constexpr const char* robot_palette[] = {"#9467bd", "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f", "#bcbd22"};

std::string rounds_plot(const Analysis& a) {
    // One line per task for the policy's success rate and one for the human intervention rate, across rounds.
    std::map<std::string, std::vector<const DetectionMetrics*>> by_task;
    for (const auto& m : primary_groups(a)) {
        auto& rounds = by_task[m.task];
        if (rounds.empty() || rounds.back()->policy_version != m.policy_version) rounds.push_back(&m);
    }
    std::size_t most = 1;
    for (const auto& [task, rounds] : by_task) most = std::max(most, rounds.size());
    Frame f{560, 260};
    // A single round sits in the middle.
    f.x0 = most == 1 ? -1 : 0;
    f.x1 = most == 1 ? 1 : static_cast<double>(most - 1);
    f.y0 = 0;
    f.y1 = 1;
    f.right = 150;
    std::string s =
        f.open("Success rate (solid) and human intervention rate (dashed) across rounds") + f.y_ticks(4, "{:.2f}");
    int colour = 0;
    for (const auto& [task, rounds] : by_task) {
        std::vector<std::pair<double, double>> sr, hir;
        for (std::size_t i = 0; i < rounds.size(); ++i) {
            const double x = f.x(static_cast<double>(i));
            if (rounds[i]->success_rate) sr.emplace_back(x, f.y(*rounds[i]->success_rate));
            if (rounds[i]->human_intervention_rate) hir.emplace_back(x, f.y(*rounds[i]->human_intervention_rate));
            s += fmt::format(R"(<text x="{}" y="{}" font-size="10" text-anchor="middle">{}</text>)", x, f.height - 14,
                             escape(rounds[i]->policy_version));
        }
        const char* c = palette[colour % 7];
        s += polyline(sr, fmt::format(R"(stroke="{}" stroke-width="2")", c));
        s += polyline(hir, fmt::format(R"(stroke="{}" stroke-width="2" stroke-dasharray="5,3")", c));
        for (const auto& [x, y] : sr) s += fmt::format(R"(<circle cx="{}" cy="{}" r="3" fill="{}"/>)", x, y, c);
        for (const auto& [x, y] : hir) {
            s += fmt::format(R"(<circle cx="{}" cy="{}" r="3" fill="white" stroke="{}"/>)", x, y, c);
        }
        s += fmt::format(R"(<text x="{}" y="{}" font-size="11" fill="{}">{}</text>)", f.width - f.right + 8,
                         f.top + 14 + 14 * colour, c, escape(task));
        ++colour;
    }
    return s + f.x_label("round (policy version)") + "</svg>";
}

std::string occupancy_plot(const Analysis& a) {
    const auto& fleet = a.fleet;
    const double row = 22;
    Frame f{900, 60 + row * static_cast<double>(std::max<std::size_t>(fleet.operators.size(), 1))};
    f.left = 110;
    f.x0 = 0;
    f.x1 = std::max(1.0, static_cast<double>(fleet.end_ns - fleet.start_ns) / 1e9);
    f.y0 = 0;
    f.y1 = static_cast<double>(std::max<std::size_t>(fleet.operators.size(), 1));
    std::string s = f.open("Operator occupancy over time (busy with a robot)");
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
    for (int i = 0; i <= 5; ++i) {
        const double v = f.x1 * i / 5;
        s += fmt::format(R"(<text x="{}" y="{}" font-size="10" text-anchor="middle">{:.0f}</text>)", f.x(v),
                         f.height - f.bottom + 12, v);
    }
    return s + f.x_label("seconds since the recording started") + "</svg>";
}

// The detector whose curve an episode plot shows: the one that alerted, else the first.
std::string shown_detector(const recording::EpisodeTrace& e) {
    if (!e.alerts.empty()) return e.alerts.front().detector().to_string();
    return e.indices.empty() ? std::string() : e.indices.begin()->first;
}

std::string episode_plot(const recording::EpisodeTrace& e) {
    const std::string detector = shown_detector(e);
    const auto& points = e.indices.at(detector);
    Frame f{300, 150};
    f.left = 40;
    f.x0 = 0;
    f.y0 = 0;
    f.x1 = 1;
    f.y1 = 1e-9;
    for (const auto& p : points) {
        f.x1 = std::max(f.x1, static_cast<double>(p.step));
        f.y1 = std::max({f.y1, p.index, p.has_threshold ? p.threshold : 0.0});
    }
    f.y1 *= 1.1;
    const std::string truth = !e.truth ? "" : e.truth->policy_would_succeed ? " · truth: fine" : " · truth: failing";
    const std::string title = fmt::format("{} #{} {} · {}{}", e.id.robot_id, e.id.episode, e.id.policy_version,
                                          messages::verdict_name(e.verdict), truth);
    std::string s = f.open(title) + f.y_ticks(2, "{:.2g}");
    std::map<std::uint32_t, std::vector<std::pair<double, double>>> curves, thresholds;  // per segment
    for (const auto& p : points) {
        curves[p.segment].emplace_back(f.x(p.step), f.y(p.index));
        if (p.has_threshold) thresholds[p.segment].emplace_back(f.x(p.step), f.y(p.threshold));
    }
    const std::uint32_t last = curves.empty() ? 0 : curves.rbegin()->first;
    for (const auto& [segment, curve] : curves) {
        s += polyline(curve,
                      fmt::format(R"(stroke="#1f77b4" stroke-width="1.5" opacity="{}")", segment == last ? 1.0 : 0.35));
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
             detection_table(a.truth_groups);
    }
    h += "<h3>Against the operators' labels</h3>\n<p>What the people said: a takeover not called a false alarm, or a "
         "failure or missed-failure verdict, marks a policy failure. This is all a real fleet has.</p>\n" +
         detection_table(a.operator_groups);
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
                     f.served, f.unserved, cell(f.occupancy));
    h += occupancy_plot(a) + "\n";

    h += "<h2>FLOAT curves</h2>\n<p>λ per step (earlier segments faded), Λ dashed, alerts red, rewind targets "
         "green.</p>\n<div class=grid>\n";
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
