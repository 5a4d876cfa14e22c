#pragma once

// Every armada service's configuration, validated at load (one schema per
// service: float_config.hpp, dispatch_config.hpp, robot_config.hpp,
// operator_config.hpp, record_config.hpp). docs/configuration.md documents
// each key; load errors name the file, the key and the line (yaml_reader.hpp).

#include <string>
#include <vector>

#include "armada/common/result.hpp"

namespace armada::config {

// The services `armada config check` knows: float, dispatch, robot, operator, record.
const std::vector<std::string>& service_kinds();
// Validates a file as the given service's configuration; the error lists every issue.
Result<void> check_config(const std::string& kind, const std::string& path);

}  // namespace armada::config
