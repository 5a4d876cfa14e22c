#pragma once

// Where commands put what they write: the default output folder of commands
// that write many files (<prefix>-<UTC time>), and one text file.

#include <fmt/format.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>

#include "armada/common/result.hpp"

namespace armada::cli {

inline std::string timestamped_folder(const std::string& prefix) {
    const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%S", std::gmtime(&now));
    return prefix + "-" + stamp;
}

// The file replaced by `text`; an Error naming it when it cannot be written (closed first, so a failed flush counts).
inline Result<void> write_text(const std::filesystem::path& path, const std::string& text) {
    std::ofstream file(path, std::ios::binary | std::ios::trunc);
    file << text;
    file.close();
    if (!file) return Error{fmt::format("{}: cannot write", path.string())};
    return success();
}

}  // namespace armada::cli
