#include "armada/config/common_settings.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <optional>

#include "armada/common/logging.hpp"
#include "schema.hpp"

namespace armada::config {

namespace {

constexpr int max_domain_id = 232;

Check<std::string> log_level() {
    return [](const std::string& value) -> std::optional<std::string> {
        auto level = logging::parse_level(value);
        if (!level) {
            return level.error().message;
        }
        return std::nullopt;
    };
}

Check<std::string> dds_profile() {
    return [](const std::string& value) -> std::optional<std::string> {
        if (value == "loopback" || value == "loopback-udp" || value == "loopback-long-lease" || value == "lan" ||
            value == "discovery-client") {
            return std::nullopt;
        }
        if (value.size() > 4 && value.ends_with(".xml")) {
            return std::nullopt;
        }
        return "must be loopback, loopback-udp, loopback-long-lease, lan, discovery-client or a path to a Fast DDS XML "
               "file, got '" +
               value + "'";
    };
}

}  // namespace

CommonSettings read_common(MapReader& root) {
    CommonSettings common;
    MapReader dds = root.map("dds");
    common.dds.domain_id = dds.optional("domain_id", 0, in_range(0, max_domain_id));
    common.dds.profile = dds.optional<std::string>("profile", "loopback", dds_profile());
    dds.finish();
    MapReader log = root.map("log");
    const std::string level = log.optional<std::string>("level", "info", log_level());
    if (auto parsed = logging::parse_level(level)) {
        common.log_level = parsed.value();
    }
    log.finish();
    return common;
}

std::array<double, 3> read_vector3(MapReader& parent, std::string_view key, std::array<double, 3> fallback) {
    MapReader vector = parent.map(key);
    std::array<double, 3> value{};
    constexpr std::array<std::string_view, 3> axes{"x", "y", "z"};
    for (std::size_t i = 0; i < axes.size(); ++i) {
        value[i] = vector.optional(axes[i], fallback[i], in_range(-10.0, 10.0));
    }
    vector.finish();
    return value;
}

Result<void> apply_environment(DdsSettings& dds) {
    if (const char* domain = std::getenv("ARMADA_DOMAIN_ID"); domain && *domain) {
        char* end = nullptr;
        const long value = std::strtol(domain, &end, 10);
        if (*end != '\0' || value < 0 || value > max_domain_id) {
            return config_error(
                fmt::format("environment variable ARMADA_DOMAIN_ID: must be an integer "
                            "between 0 and {}, got '{}'",
                            max_domain_id, domain));
        }
        dds.domain_id = static_cast<int>(value);
    }
    if (const char* profile = std::getenv("ARMADA_DDS_PROFILE"); profile && *profile) {
        if (auto problem = dds_profile()(profile)) {
            return config_error("environment variable ARMADA_DDS_PROFILE: " + *problem);
        }
        dds.profile = profile;
    }
    return success();
}

}  // namespace armada::config
