#include "armada/common/estimate.hpp"

#include <algorithm>
#include <cmath>

namespace armada {

nlohmann::json to_json(const Estimate& e) {
    if (!e.value) return nullptr;
    return {{"value", *e.value}, {"low", e.low}, {"high", e.high}};
}

Estimate wilson(long long successes, long long trials, double z) {
    if (trials <= 0) return {};
    const double n = static_cast<double>(trials);
    const double p = static_cast<double>(successes) / n;
    const double centre = (p + z * z / (2 * n)) / (1 + z * z / n);
    const double half = z / (1 + z * z / n) * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n));
    // The interval holds p; rounding at p = 0 or 1 would leave it a hair outside.
    return {p, std::min(p, std::max(0.0, centre - half)), std::max(p, std::min(1.0, centre + half))};
}

}  // namespace armada
