#include "armada/common/loop_watch.hpp"

namespace armada {

std::size_t LoopWatch::add(std::string name) {
    slots_.emplace_back(std::move(name), Clock::now().time_since_epoch().count());
    return slots_.size() - 1;
}

void LoopWatch::beat(std::size_t loop) {
    slots_[loop].last_beat.store(Clock::now().time_since_epoch().count(), std::memory_order_relaxed);
}

std::optional<LoopWatch::Stall> LoopWatch::stalled(std::chrono::milliseconds bound, Clock::time_point now) const {
    std::optional<Stall> worst;
    for (const auto& slot : slots_) {
        const Clock::time_point last{Clock::duration(slot.last_beat.load(std::memory_order_relaxed))};
        const auto silent = std::chrono::duration_cast<std::chrono::milliseconds>(now - last);
        if (silent > bound && (!worst || silent > worst->silent)) {
            worst = Stall{slot.name, silent};
        }
    }
    return worst;
}

}  // namespace armada
