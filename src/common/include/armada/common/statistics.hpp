#pragma once

// numpy.percentile(values, q) with the default linear method; q in [0, 100].
// Every latency summary and FLOAT's threshold use the same definition.

#include <algorithm>
#include <cmath>
#include <vector>

namespace armada {

inline double percentile(std::vector<double> values, double q) {
    if (values.empty()) {
        return 0.0;
    }
    std::sort(values.begin(), values.end());
    const double rank = q / 100.0 * static_cast<double>(values.size() - 1);
    const auto below = static_cast<std::size_t>(std::floor(rank));
    const auto above = std::min(below + 1, values.size() - 1);
    const double fraction = rank - static_cast<double>(below);
    return values[below] + (values[above] - values[below]) * fraction;
}

}  // namespace armada
