#pragma once

// Inline SVG and the page frame for the HTML reports (deployment analysis,
// experiments): no scripts, no network. A Frame maps data ranges onto a plot area.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace armada::analysis::svg {

inline std::string escape(const std::string& text) {
    std::string out;
    for (char c : text) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

inline constexpr const char* palette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf"};

// Round values for an axis over [lo, hi]: steps of 1, 2, 2.5 or 5 times a
// power of ten, from the last multiple at or below lo to the first at or
// above hi, at most about max_ticks intervals.
inline std::vector<double> nice_ticks(double lo, double hi, int max_ticks = 5) {
    if (!std::isfinite(lo)) lo = 0;
    if (!std::isfinite(hi) || !(hi > lo)) hi = lo + 1;
    const double rough = (hi - lo) / std::max(max_ticks, 1);
    const int exponent = static_cast<int>(std::floor(std::log10(rough)));
    const double power = std::pow(10.0, exponent);
    double multiple = 10;
    for (const double m : {1.0, 2.0, 2.5, 5.0}) {
        if (power * m >= rough * (1 - 1e-9)) {
            multiple = m;
            break;
        }
    }
    const double step = power * multiple;
    // Each tick as k * multiple over a power of ten that is a whole number, so 0.15 is 0.15, not 0.1 + 0.05.
    const double scale = std::pow(10.0, std::abs(exponent));
    const auto tick = [&](long long k) {
        return exponent < 0 ? static_cast<double>(k) * multiple / scale : static_cast<double>(k) * multiple * scale;
    };
    std::vector<double> ticks;
    if (step > std::max(std::abs(lo), std::abs(hi)) * 1e-12) {
        const auto first = static_cast<long long>(std::floor(lo / step + 1e-9));
        for (long long k = first; ticks.size() < 1000; ++k) {
            ticks.push_back(tick(k));
            if (ticks.back() >= hi - step * 1e-9) break;
        }
    }
    if (ticks.size() < 2) ticks = {lo, hi};  // a range too narrow for its doubles
    return ticks;
}

// A tick's text: as many decimals as the step between ticks needs.
inline std::string tick_label(double value, double step) {
    int decimals = 0;
    while (decimals < 6) {
        const double scaled = std::abs(step) * std::pow(10.0, decimals);
        if (std::abs(scaled - std::round(scaled)) < 1e-6 * std::max(1.0, scaled)) break;
        ++decimals;
    }
    return fmt::format("{:.{}f}", value, decimals);
}

// How one series looks in a legend.
enum class Mark { line, dashed, dot, hollow_dot, box };
struct LegendEntry {
    std::string label;
    std::string colour;
    Mark mark = Mark::line;
};

// A column of legend entries from (x, y), 14 px apart.
inline std::string legend(const std::vector<LegendEntry>& entries, double x, double y) {
    std::string s;
    for (std::size_t i = 0; i < entries.size(); ++i) {
        const auto& e = entries[i];
        const double row = y + 14 * static_cast<double>(i);
        switch (e.mark) {
            case Mark::line:
            case Mark::dashed:
                s +=
                    fmt::format(R"(<line x1="{}" x2="{}" y1="{}" y2="{}" stroke="{}" stroke-width="2"{}/>)", x, x + 18,
                                row - 4, row - 4, e.colour, e.mark == Mark::dashed ? R"( stroke-dasharray="5,3")" : "");
                break;
            case Mark::dot:
            case Mark::hollow_dot:
                s += fmt::format(R"(<circle cx="{}" cy="{}" r="3.5" fill="{}" stroke="{}"/>)", x + 9, row - 4,
                                 e.mark == Mark::dot ? e.colour : "white", e.colour);
                break;
            case Mark::box:
                s += fmt::format(R"(<rect x="{}" y="{}" width="14" height="10" fill="{}"/>)", x + 2, row - 9, e.colour);
                break;
        }
        s += fmt::format(R"(<text x="{}" y="{}" font-size="11">{}</text>)", x + 24, row, escape(e.label));
    }
    return s;
}

// Maps data ranges onto a plot area inside an SVG of width x height.
struct Frame {
    double width, height, left = 50, right = 12, top = 22, bottom = 32;
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    double title_size = 12;
    double x(double v) const { return left + (v - x0) / std::max(x1 - x0, 1e-12) * (width - left - right); }
    double y(double v) const { return height - bottom - (v - y0) / std::max(y1 - y0, 1e-12) * (height - top - bottom); }

    std::string open(const std::string& title) const {
        std::string s =
            fmt::format(R"(<svg xmlns="http://www.w3.org/2000/svg" width="{0}" height="{1}" viewBox="0 0 {0} {1}">)",
                        width, height);
        s += fmt::format(R"(<rect x="{}" y="{}" width="{}" height="{}" fill="#fafafa" stroke="#bbb"/>)", left, top,
                         width - left - right, height - top - bottom);
        s += fmt::format(R"(<text x="{}" y="14" font-size="{}" font-weight="bold">{}</text>)", left, title_size,
                         escape(title));
        return s;
    }
    // y1 raised to the round tick at or above `highest`, so the top tick closes the axis.
    void fit_y(double highest, int max_ticks = 4) {
        y1 = nice_ticks(y0, std::max(highest, y0 + 1e-12), max_ticks).back();
    }
    void fit_x(double highest, int max_ticks = 5) {
        x1 = nice_ticks(x0, std::max(highest, x0 + 1e-12), max_ticks).back();
    }

    // Round ticks with labels and faint grid lines across the plot.
    std::string y_axis(int max_ticks = 4) const {
        const auto ticks = nice_ticks(y0, y1, max_ticks);
        const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1.0;
        std::string s;
        for (const double v : ticks) {
            if (v < y0 - 1e-12 || v > y1 + 1e-12) continue;
            s += fmt::format(R"(<line x1="{}" x2="{}" y1="{:.1f}" y2="{:.1f}" stroke="#e4e4e4"/>)", left, width - right,
                             y(v), y(v));
            s += fmt::format(R"(<text x="{}" y="{:.1f}" font-size="10" text-anchor="end">{}</text>)", left - 4,
                             y(v) + 3, tick_label(v, step));
        }
        return s;
    }
    std::string x_axis(int max_ticks = 5) const {
        const auto ticks = nice_ticks(x0, x1, max_ticks);
        const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1.0;
        std::string s;
        for (const double v : ticks) {
            if (v < x0 - 1e-12 || v > x1 + 1e-12) continue;
            s += fmt::format(R"(<line x1="{0:.1f}" x2="{0:.1f}" y1="{1}" y2="{2}" stroke="#888"/>)", x(v),
                             height - bottom, height - bottom + 3);
            s += x_category(v, tick_label(v, step));
        }
        return s;
    }
    // A category's name under the x axis at data position v.
    std::string x_category(double v, const std::string& text) const {
        return fmt::format(R"(<text x="{:.1f}" y="{}" font-size="10" text-anchor="middle">{}</text>)", x(v),
                           height - bottom + 13, escape(text));
    }
    std::string x_label(const std::string& text) const {
        return fmt::format(R"(<text x="{}" y="{}" font-size="10" text-anchor="middle">{}</text>)",
                           (left + width - right) / 2, height - 3, escape(text));
    }
    std::string y_label(const std::string& text) const {
        const double cy = (top + height - bottom) / 2;
        return fmt::format(
            R"svg(<text x="11" y="{0}" font-size="10" text-anchor="middle" transform="rotate(-90 11 {0})">{1}</text>)svg",
            cy, escape(text));
    }
    // A vertical interval at x from low to high, with caps.
    std::string whisker(double x_px, double low, double high, const std::string& colour) const {
        return fmt::format(
            R"(<path d="M{0:.1f},{1:.1f}V{2:.1f}M{3:.1f},{1:.1f}H{4:.1f}M{3:.1f},{2:.1f}H{4:.1f}" stroke="{5}" fill="none"/>)",
            x_px, y(low), y(high), x_px - 3, x_px + 3, colour);
    }
};

// The reports' common start: doctype, one stylesheet, the title as heading.
inline std::string page_start(const std::string& title) {
    return fmt::format(R"(<!DOCTYPE html><html><head><meta charset="utf-8"><title>{0}</title><style>
body {{ font-family: "DejaVu Sans", sans-serif; margin: 20px; color: #222; }}
table {{ border-collapse: collapse; font-size: 12px; margin-bottom: 16px; }}
th, td {{ border: 1px solid #ccc; padding: 2px 5px; text-align: right; }}
th {{ background: #eee; }} td.l {{ text-align: left; }} td small {{ white-space: nowrap; }}
.grid {{ display: flex; flex-wrap: wrap; gap: 6px; }} .warn {{ color: #a40; }}
</style></head><body><h1>{0}</h1>
)",
                       escape(title));
}

inline std::string polyline(const std::vector<std::pair<double, double>>& points, const std::string& style) {
    std::string s = "<polyline fill=\"none\" " + style + " points=\"";
    for (const auto& [x, y] : points) s += fmt::format("{:.1f},{:.1f} ", x, y);
    return s + "\"/>";
}

}  // namespace armada::analysis::svg
