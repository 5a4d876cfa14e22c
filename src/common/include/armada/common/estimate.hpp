#pragma once

// A rate with its 95 % interval, as every report shows one: Wilson's score
// interval for a proportion (also right for small counts and for 0 or 1).

#include <nlohmann/json.hpp>

#include <optional>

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

}  // namespace armada
