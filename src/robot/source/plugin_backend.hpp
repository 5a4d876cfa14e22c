#pragma once

// The node's side of a backend plugin (armada/robot/backend_plugin.hpp): the
// library loaded, its ABI stamp checked, and every call forwarded with the
// exceptions a plugin lets escape turned into errors.

#include <memory>

#include "armada/robot/backend_plugin.hpp"

namespace armada::robot {

Result<std::unique_ptr<RobotBackend>> load_backend_plugin(const std::string& path, const PluginContext& context);

}  // namespace armada::robot
