#pragma once

// The default output folder of commands that write many files: <prefix>-<UTC time>.

#include <chrono>
#include <ctime>
#include <string>

namespace armada::cli {

inline std::string timestamped_folder(const std::string& prefix) {
    const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%S", std::gmtime(&now));
    return prefix + "-" + stamp;
}

}  // namespace armada::cli
