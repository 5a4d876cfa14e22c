#include "armada/common/logging.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <array>
#include <memory>

namespace armada::logging {

void init(const LogOptions& options) {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    std::string name = options.component;
    if (!options.instance_id.empty()) {
        name += "/" + options.instance_id;
    }
    auto logger = std::make_shared<spdlog::logger>(name, sink);
    // ISO-8601 UTC timestamps so lines from several hosts sort together.
    logger->set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %^%-5l%$ [%n] %v", spdlog::pattern_time_type::utc);
    logger->set_level(options.level);
    logger->flush_on(spdlog::level::warn);
    spdlog::set_default_logger(std::move(logger));
}

Result<spdlog::level::level_enum> parse_level(std::string_view text) {
    constexpr std::array<std::pair<std::string_view, spdlog::level::level_enum>, 7> levels{{
        {"trace", spdlog::level::trace},
        {"debug", spdlog::level::debug},
        {"info", spdlog::level::info},
        {"warn", spdlog::level::warn},
        {"error", spdlog::level::err},
        {"critical", spdlog::level::critical},
        {"off", spdlog::level::off},
    }};
    for (const auto& [name, level] : levels) {
        if (text == name) {
            return level;
        }
    }
    return Error{"unknown log level '" + std::string(text) +
                 "' (expected trace, debug, info, warn, error, critical or off)"};
}

}  // namespace armada::logging
