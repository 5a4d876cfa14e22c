#include "armada/experiment/intervals.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "armada/common/statistics.hpp"

namespace armada::experiment {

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

}  // namespace armada::experiment
