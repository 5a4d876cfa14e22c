#pragma once

// Confidence intervals for the experiment's rates: Wilson's score interval
// for a proportion, and the percentile bootstrap for statistics of episodes.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace armada::experiment {

struct Estimate {
    std::optional<double> value;  // none: undefined (no episode to count)
    double low = 0.0;             // 95 % interval
    double high = 0.0;
};

// {"value", "low", "high"}; null when undefined.
nlohmann::json to_json(const Estimate& estimate);

// successes of trials; none when trials == 0.
Estimate wilson(int successes, int trials, double z = 1.959964);

// statistic over `episodes` resampled with replacement `resamples` times
// (indices into the caller's data); undefined resamples are skipped.
Estimate bootstrap(std::size_t episodes, const std::function<std::optional<double>(const std::vector<std::size_t>&)>& statistic,
                   int resamples = 2000, std::uint32_t seed = 7);

}  // namespace armada::experiment
