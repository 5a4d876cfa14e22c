#pragma once

// One logging setup for every armada process: levels, timestamps, and the
// component and instance (robot or operator id) on every line, on stderr so
// that stdout stays free for --json output.

#include <spdlog/spdlog.h>

#include <string>
#include <string_view>

#include "armada/common/result.hpp"

namespace armada::logging {

struct LogOptions {
    std::string component = "armada";  // e.g. "robot", "float", "dispatch"
    std::string instance_id;           // e.g. "robot_1"; empty for singletons
    spdlog::level::level_enum level = spdlog::level::info;
};

// Replaces the default logger; safe to call again (tests, subcommands).
void init(const LogOptions& options);

// Accepts trace, debug, info, warn, error, critical, off.
Result<spdlog::level::level_enum> parse_level(std::string_view text);

}  // namespace armada::logging
