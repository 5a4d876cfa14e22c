#include "armada/float_core/rewind.hpp"

#include <algorithm>

namespace armada::float_core {

int rewind_step(std::span<const IndexPoint> history, int t0, double index_t0, double ratio, int floor) {
    const double limit = ratio * index_t0;
    for (auto point = history.rbegin(); point != history.rend(); ++point) {
        if (point->step >= t0) {
            continue;
        }
        if (point->step <= floor || point->step < 1) {
            break;
        }
        if (point->index <= limit) {
            return point->step;
        }
    }
    return std::max(floor, 0);
}

}  // namespace armada::float_core
