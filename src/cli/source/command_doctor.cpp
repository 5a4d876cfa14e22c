// armada doctor: checks that DDS works on this host with the chosen profile.
// It publishes a known sample of every topic type from a child process and
// checks that each arrives intact, and that every peer keeps its locators on
// the host when the profile is loopback.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>
#include <optional>

#include "armada/common/process.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/config/common_settings.hpp"
#include "armada/dds/profiles.hpp"
#include "armada/dds/self_check.hpp"
#include "commands.hpp"
#include "service_options.hpp"

namespace armada::cli {

namespace {

struct DoctorArgs {
    DdsOverrides dds;
    double timeout_s = 20.0;
    std::string role = "both";
    bool json = false;
};

// Starts `armada doctor --role publish` with the same DDS settings.
Result<pid_t> spawn_publisher(const config::DdsSettings& dds, double duration_s) {
    return spawn_process(self_executable(), {"doctor", "--role", "publish", "--domain", std::to_string(dds.domain_id),
                                             "--profile", dds.profile, "--timeout", fmt::format("{}", duration_s)});
}

int print_report(const dds::SelfCheckReport& report, const config::DdsSettings& dds, bool check_locators, bool json) {
    std::size_t violations = 0;
    for (const auto& peer : report.peers) {
        violations += peer.violations.size();
    }
    const bool ok = report.all_received() && (!check_locators || violations == 0);
    if (json) {
        nlohmann::json out{{"profile", dds.profile}, {"domain_id", dds.domain_id}, {"ok", ok}};
        out["topics"] = nlohmann::json::array();
        for (const auto& topic : report.topics) {
            out["topics"].push_back({{"topic", topic.topic},
                                     {"received", topic.received},
                                     {"intact", topic.intact},
                                     {"age_ms", topic.age_ms}});
        }
        out["peers"] = nlohmann::json::array();
        for (const auto& peer : report.peers) {
            out["peers"].push_back({{"name", peer.name}, {"locators", peer.locators}, {"violations", peer.violations}});
        }
        std::cout << out.dump(2) << '\n';
        return ok ? exit_success : exit_runtime_failure;
    }
    std::cout << fmt::format("{:<30} {:<9} {:<7} {:>10}\n", "TOPIC", "RECEIVED", "INTACT", "AGE");
    std::size_t received = 0;
    for (const auto& topic : report.topics) {
        received += topic.intact ? 1 : 0;
        std::cout << fmt::format("{:<30} {:<9} {:<7} {:>7.2f} ms\n", topic.topic, topic.received ? "yes" : "NO",
                                 topic.intact ? "yes" : "NO", topic.age_ms);
    }
    for (const auto& peer : report.peers) {
        std::cout << fmt::format("peer {}: {}\n", peer.name, fmt::join(peer.locators, ", "));
        for (const auto& violation : peer.violations) {
            std::cout << fmt::format("  leaves the host: {}\n", violation);
        }
    }
    std::cout << fmt::format("{}: {}/{} topics intact over profile {} on domain {}\n", ok ? "OK" : "FAILED", received,
                             report.topics.size(), dds.profile, dds.domain_id);
    return ok ? exit_success : exit_runtime_failure;
}

}  // namespace

void add_doctor_command(CLI::App& app, Run& run) {
    auto* command =
        app.add_subcommand("doctor", "Check DDS on this host: exchange every topic type between two processes");
    auto args = std::make_shared<DoctorArgs>();
    args->dds.add_to(*command, environment_defaults);
    command->add_option("--timeout", args->timeout_s, "Seconds to wait for every topic")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    command->add_option("--role", args->role, "both (default), or one side: publish, subscribe")
        ->check(CLI::IsMember({"both", "publish", "subscribe"}));
    command->add_flag("--json", args->json, "Print the report as JSON");
    command->callback([&run, args] {
        run = [args] {
            auto settings = args->dds.settings();
            if (!settings) {
                spdlog::error("{}", settings.error().message);
                return exit_usage_error;
            }
            const config::DdsSettings& dds = settings.value();
            Shutdown::install();
            const auto timeout = std::chrono::milliseconds(static_cast<long>(args->timeout_s * 1000));
            dds::ParticipantOptions options{dds.domain_id, dds.profile, "armada-doctor-" + args->role};

            if (args->role == "publish") {
                auto published = dds::run_self_check_publisher(options, timeout, std::chrono::milliseconds(100));
                if (!published) {
                    spdlog::error("{}", published.error().message);
                    return exit_runtime_failure;
                }
                return exit_success;
            }

            std::optional<pid_t> child;
            if (args->role == "both") {
                auto pid = spawn_publisher(dds, args->timeout_s + 5.0);
                if (!pid) {
                    spdlog::error("{}", pid.error().message);
                    return exit_runtime_failure;
                }
                child = pid.value();
            }
            auto report = dds::run_self_check_subscriber(options, timeout);
            if (child) {
                terminate_and_wait(*child);
            }
            if (!report) {
                spdlog::error("{}", report.error().message);
                return exit_runtime_failure;
            }
            return print_report(report.value(), dds, dds.profile == "loopback", args->json);
        };
    });
}

}  // namespace armada::cli
