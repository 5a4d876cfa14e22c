#pragma once

// What every service subcommand does with its configuration: a YAML file (or
// the defaults and the environment when none is given), then --domain and
// --profile from the command line over both.

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <optional>
#include <string>

#include "armada/common/result.hpp"
#include "armada/config/common_settings.hpp"
#include "armada/config/yaml_reader.hpp"
#include "armada/dds/profiles.hpp"

namespace armada::cli {

// The defaults of a program that reads no configuration file.
inline constexpr const char* environment_defaults = "ARMADA_DOMAIN_ID / ARMADA_DDS_PROFILE, else 0 / loopback";

struct DdsOverrides {
    std::optional<int> domain_id;
    std::optional<std::string> profile;
    bool insecure = false;

    // `defaults`: what applies without the flag (the configuration, or the environment).
    void add_to(CLI::App& command, const std::string& defaults = "the configuration, else the environment") {
        command.add_option("--domain", domain_id, fmt::format("DDS domain id (default: {})", defaults))
            ->check(CLI::Range(0, 232));
        command.add_option(
            "--profile", profile,
            fmt::format("loopback, loopback-udp, loopback-long-lease, lan, discovery-client or an XML file "
                        "(default: {})",
                        defaults));
        command.add_flag("--insecure", insecure,
                         "run a networked profile (lan, discovery-client, a site's XML) without DDS Security: anyone "
                         "on the network can read and steer the fleet (ARMADA_DDS_INSECURE=1)");
    }

    // Command line over environment over file.
    Result<void> apply(config::DdsSettings& dds) const {
        if (insecure) {
            ::setenv("ARMADA_DDS_INSECURE", "1", 1);  // what every participant checks; child processes inherit it
        }
        dds.domain_id = domain_id.value_or(dds.domain_id);
        dds.profile = profile.value_or(dds.profile);
        if (auto resolved = dds::resolve_profile(dds.profile); !resolved) {
            return Error{fmt::format("--profile: {}", resolved.error().message)};
        }
        return success();
    }

    // A program without a configuration file: the environment, then the command line.
    Result<config::DdsSettings> settings() const {
        config::DdsSettings dds;
        if (auto env = config::apply_environment(dds); !env) {
            return env.error();
        }
        if (auto applied = apply(dds); !applied) {
            return applied.error();
        }
        return dds;
    }
};

// A flag whose value is one of a configuration enum's names.
template <class E, std::size_t N>
CLI::Option* add_choice(CLI::App& command, const std::string& flag, std::optional<E>& target,
                        const std::array<config::Choice<E>, N>& choices, const std::string& description) {
    return command
        .add_option_function<std::string>(
            flag, [&target, choices](const std::string& name) { target = config::parse_choice(choices, name); },
            description)
        ->check(CLI::IsMember(config::choice_names(choices)));
}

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
