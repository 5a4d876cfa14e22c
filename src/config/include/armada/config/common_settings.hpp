#pragma once

// What every armada service's configuration has: its DDS domain and
// profile, and its log level.

#include <spdlog/common.h>

#include <string>

#include "armada/common/result.hpp"

namespace armada::config {

struct DdsSettings {
    int domain_id = 0;                 // 0..232 (RTPS port formula limit)
    std::string profile = "loopback";  // loopback | loopback-udp | lan | discovery-client | path to an XML file
};

struct CommonSettings {
    DdsSettings dds;
    spdlog::level::level_enum log_level = spdlog::level::info;
};

// ARMADA_DOMAIN_ID and ARMADA_DDS_PROFILE override the file (tests, the demo
// and systemd drop-ins use them); a bad value names the variable.
Result<void> apply_environment(DdsSettings& dds);

}  // namespace armada::config
