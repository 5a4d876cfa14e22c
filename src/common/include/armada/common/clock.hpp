#pragma once

#include <chrono>
#include <cstdint>

namespace armada {

// Wall-clock stamp carried in samples (stamp_ns fields): comparable across hosts.
inline std::int64_t now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
        .count();
}

}  // namespace armada
