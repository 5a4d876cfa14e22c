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

// The last `capacity` values (a ring), for latency and wait percentiles in
// status messages.
class RollingWindow {
public:
    explicit RollingWindow(std::size_t capacity) : capacity_(capacity) {}

    void add(double value) {
        if (values_.size() < capacity_) {
            values_.push_back(value);
        } else {
            values_[next_] = value;
        }
        next_ = (next_ + 1) % capacity_;
    }
    bool empty() const { return values_.empty(); }
    // 0 when empty.
    double percentile(double q) const { return armada::percentile(values_, q); }

private:
    std::size_t capacity_;
    std::size_t next_ = 0;
    std::vector<double> values_;
};

}  // namespace armada
