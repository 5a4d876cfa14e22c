#pragma once

// What every service schema's reader shares (internal to the config library).

#include <array>
#include <functional>
#include <string>
#include <string_view>

#include "armada/common/result.hpp"
#include "armada/config/common_settings.hpp"
#include "armada/config/yaml_reader.hpp"

namespace armada::config {

// dds and log.
CommonSettings read_common(MapReader& root);
std::array<double, 3> read_vector3(MapReader& parent, std::string_view key, std::array<double, 3> fallback);

// Opens, reads with `read` and reports every issue at once; then the environment.
template <class Config>
Result<Config> load(const std::string& path, const std::function<Config(MapReader&)>& read) {
    Issues issues;
    auto root = MapReader::open_file(path, issues);
    if (!root) {
        return config_error(issues.to_string());
    }
    Config config = read(*root);
    root->finish();
    if (!issues.empty()) {
        return config_error(issues.to_string());
    }
    if (auto env = apply_environment(config.common.dds); !env) {
        return env.error();
    }
    return config;
}

}  // namespace armada::config
