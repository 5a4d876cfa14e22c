#pragma once

// Confidence intervals for the experiment's rates: Wilson's score interval
// for a proportion (armada/common/estimate.hpp), and the percentile bootstrap
// for statistics of episodes.

#include "armada/common/estimate.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace armada::experiment {

// statistic over `episodes` resampled with replacement `resamples` times
// (indices into the caller's data); undefined resamples are skipped.
Estimate bootstrap(std::size_t episodes,
                   const std::function<std::optional<double>(const std::vector<std::size_t>&)>& statistic,
                   int resamples = 2000, std::uint32_t seed = 7);

}  // namespace armada::experiment
