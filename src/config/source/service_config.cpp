#include "armada/config/service_config.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "armada/config/dispatch_config.hpp"
#include "armada/config/float_config.hpp"
#include "armada/config/operator_config.hpp"
#include "armada/config/record_config.hpp"
#include "armada/config/robot_config.hpp"

namespace armada::config {

namespace {

template <class Config>
Result<void> discard_value(Result<Config> result) {
    if (!result) {
        return result.error();
    }
    return success();
}

}  // namespace

const std::vector<std::string>& service_kinds() {
    static const std::vector<std::string> kinds{"float", "dispatch", "robot", "operator", "record"};
    return kinds;
}

Result<void> check_config(const std::string& kind, const std::string& path) {
    if (kind == "float") return discard_value(load_float_config(path));
    if (kind == "dispatch") return discard_value(load_dispatch_config(path));
    if (kind == "robot") return discard_value(load_robot_config(path));
    if (kind == "operator") return discard_value(load_operator_config(path));
    if (kind == "record") return discard_value(load_record_config(path));
    return config_error(fmt::format("unknown service '{}' (expected {})", kind, fmt::join(service_kinds(), ", ")));
}

}  // namespace armada::config
