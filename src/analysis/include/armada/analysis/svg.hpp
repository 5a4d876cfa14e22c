#pragma once

// Inline SVG and the page frame for the HTML reports (deployment analysis,
// experiments): no scripts, no network. A Frame maps data ranges onto a plot area.

#include <fmt/format.h>

#include <algorithm>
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

// Maps data ranges onto a plot area inside an SVG of width x height.
struct Frame {
    double width, height, left = 46, right = 12, top = 22, bottom = 28;
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    double x(double v) const { return left + (v - x0) / std::max(x1 - x0, 1e-12) * (width - left - right); }
    double y(double v) const { return height - bottom - (v - y0) / std::max(y1 - y0, 1e-12) * (height - top - bottom); }

    std::string open(const std::string& title) const {
        std::string s =
            fmt::format(R"(<svg xmlns="http://www.w3.org/2000/svg" width="{0}" height="{1}" viewBox="0 0 {0} {1}">)",
                        width, height);
        s += fmt::format(R"(<rect x="{}" y="{}" width="{}" height="{}" fill="#fafafa" stroke="#bbb"/>)", left, top,
                         width - left - right, height - top - bottom);
        s += fmt::format(R"(<text x="{}" y="14" font-size="12" font-weight="bold">{}</text>)", left, escape(title));
        return s;
    }
    std::string y_ticks(int n, const char* format) const {
        std::string s;
        for (int i = 0; i <= n; ++i) {
            const double v = y0 + (y1 - y0) * i / n;
            s += fmt::format(R"(<text x="{}" y="{}" font-size="10" text-anchor="end">{}</text>)", left - 4, y(v) + 3,
                             fmt::format(fmt::runtime(format), v));
        }
        return s;
    }
    std::string x_label(const std::string& text) const {
        return fmt::format(R"(<text x="{}" y="{}" font-size="10" text-anchor="middle">{}</text>)",
                           (left + width - right) / 2, height - 4, escape(text));
    }
};

// The reports' common start: doctype, one stylesheet, the title as heading.
inline std::string page_start(const std::string& title) {
    return fmt::format(R"(<!DOCTYPE html><html><head><meta charset="utf-8"><title>{0}</title><style>
body {{ font-family: "DejaVu Sans", sans-serif; margin: 20px; color: #222; }}
table {{ border-collapse: collapse; font-size: 13px; margin-bottom: 16px; }}
th, td {{ border: 1px solid #ccc; padding: 3px 8px; text-align: right; }}
th {{ background: #eee; }} td.l {{ text-align: left; }}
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
