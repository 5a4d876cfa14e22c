#include "armada/common/estimate.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "armada/common/statistics.hpp"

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

Estimate bootstrap(std::size_t episodes,
                   const std::function<std::optional<double>(const std::vector<std::size_t>&)>& statistic,
                   int resamples, std::uint32_t seed) {
    std::vector<std::size_t> all(episodes);
    std::iota(all.begin(), all.end(), std::size_t{0});
    Estimate estimate;
    estimate.value = statistic(all);
    if (!estimate.value || episodes == 0) return estimate;
    std::mt19937 rng(seed);
    std::uniform_int_distribution<std::size_t> pick(0, episodes - 1);
    std::vector<double> values;
    std::vector<std::size_t> sample(episodes);
    for (int r = 0; r < resamples; ++r) {
        for (auto& i : sample) i = pick(rng);
        if (const auto v = statistic(sample)) values.push_back(*v);
    }
    if (values.empty()) return estimate;
    estimate.low = percentile(values, 2.5);
    estimate.high = percentile(values, 97.5);
    return estimate;
}

}  // namespace armada
