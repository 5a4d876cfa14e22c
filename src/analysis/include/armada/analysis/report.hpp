#pragma once

// An Analysis for people and for scripts: a terminal table, JSON (every
// number the table shows and every episode), and a self-contained HTML
// report whose plots are inline SVG, so it opens anywhere without a network.

#include <nlohmann/json.hpp>

#include <string>

#include "armada/analysis/metrics.hpp"

namespace armada::analysis {

nlohmann::json to_json(const Analysis& analysis);
// One group's counts and rates, with the kind of label and Wilson intervals.
nlohmann::json to_json(const DetectionMetrics& metrics);
std::string render_table(const Analysis& analysis);

struct HtmlOptions {
    std::string title = "armada deployment report";
    std::size_t max_episode_plots = 60;  // FLOAT curves drawn; the rest are listed
};
std::string render_html(const Analysis& analysis, const HtmlOptions& options = {});

}  // namespace armada::analysis
