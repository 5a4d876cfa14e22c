// armada config check <service> <file>: validates a service configuration.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>

#include "armada/config/service_config.hpp"
#include "commands.hpp"

namespace armada::cli {

namespace {

struct CheckArgs {
    std::string service;
    std::string file;
    bool json = false;
};

}  // namespace

void add_config_command(CLI::App& app, Run& run) {
    auto* command = app.add_subcommand("config", "Validate service configuration files");
    command->require_subcommand(1);
    auto* check = command->add_subcommand("check",
                                          "Validate a YAML file as a service's configuration; lists every problem with "
                                          "file, line and key");
    auto args = std::make_shared<CheckArgs>();
    check->add_option("service", args->service, "float, dispatch, robot, operator or record")
        ->required()
        ->check(CLI::IsMember(config::service_kinds()));
    check->add_option("file", args->file, "The YAML file")->required();
    check->add_flag("--json", args->json, "Print the result as JSON");
    check->callback([&run, args] {
        run = [args] {
            const auto result = config::check_config(args->service, args->file);
            if (args->json) {
                nlohmann::json out{{"service", args->service},
                                   {"file", args->file},
                                   {"valid", result.ok()},
                                   {"errors", nlohmann::json::array()}};
                if (!result) {
                    std::string line;
                    std::istringstream lines(result.error().message);
                    while (std::getline(lines, line)) {
                        out["errors"].push_back(line);
                    }
                }
                std::cout << out.dump(2) << '\n';
            } else if (result) {
                std::cout << fmt::format("{}: valid {} configuration\n", args->file, args->service);
            } else {
                std::cerr << result.error().message << '\n';
            }
            return result ? exit_success : exit_usage_error;
        };
    });
}

}  // namespace armada::cli
