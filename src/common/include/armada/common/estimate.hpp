#pragma once

// A rate with its 95 % interval, as every report shows one: Wilson's score
// interval for a proportion (also right for small counts and for 0 or 1),
// and the percentile bootstrap over episodes for a statistic that is no
// single proportion of independent trials (balanced accuracy; a rate over
// steps, which within an episode are not independent).

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace armada {

struct Estimate {
    std::optional<double> value;  // none: undefined (nothing to count)
    double low = 0.0;             // 95 % interval
    double high = 0.0;
};

// {"value", "low", "high"}; null when undefined.
nlohmann::json to_json(const Estimate& estimate);

// successes of trials; undefined when trials == 0.
Estimate wilson(long long successes, long long trials, double z = 1.959964);

// statistic over `episodes` resampled with replacement `resamples` times
// (indices into the caller's data); undefined resamples are skipped.
Estimate bootstrap(std::size_t episodes,
                   const std::function<std::optional<double>(const std::vector<std::size_t>&)>& statistic,
                   int resamples = 2000, std::uint32_t seed = 7);

}  // namespace armada
