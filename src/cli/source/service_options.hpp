#pragma once

// What every service subcommand does with its configuration: a YAML file (or
// the defaults and the environment when none is given), then --domain and
// --profile from the command line over both.

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <optional>
#include <string>

#include "armada/common/result.hpp"
#include "armada/config/service_config.hpp"
#include "armada/dds/profiles.hpp"

namespace armada::cli {

struct DdsOverrides {
    std::optional<int> domain_id;
    std::optional<std::string> profile;

    void add_to(CLI::App& command) {
        command.add_option("--domain", domain_id, "DDS domain id (overrides the configuration)")
            ->check(CLI::Range(0, 232));
        command.add_option("--profile", profile,
                           "loopback, loopback-udp, lan, discovery-client or an XML file "
                           "(overrides the configuration)");
    }

    // Command line over environment over file.
    Result<void> apply(config::DdsSettings& dds) const {
        dds.domain_id = domain_id.value_or(dds.domain_id);
        dds.profile = profile.value_or(dds.profile);
        if (auto resolved = dds::resolve_profile(dds.profile); !resolved) {
            return Error{fmt::format("--profile: {}", resolved.error().message)};
        }
        return success();
    }
};

// The file's configuration, or the defaults with the environment applied;
// then the command line's DDS settings.
template <class Config, class Load>
Result<Config> load_service_config(const std::string& file, Load load, const DdsOverrides& dds) {
    Config config;
    if (!file.empty()) {
        auto loaded = load(file);
        if (!loaded) {
            return loaded.error();
        }
        config = std::move(loaded).value();
    } else if (auto env = config::apply_environment(config.common.dds); !env) {
        return env.error();
    }
    if (auto applied = dds.apply(config.common.dds); !applied) {
        return applied.error();
    }
    return config;
}

}  // namespace armada::cli
