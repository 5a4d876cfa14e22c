#pragma once

// The files of an `armada float serve` for process tests: a synthetic expert
// library, a calibration with one success (so the threshold is exactly that
// value) and float.yaml; rollouts for `armada float feed`, and `armada float
// eval`'s numbers on them as the reference.

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "process.hpp"
#include "synthetic_float.hpp"

namespace armada::test {

struct ServiceFiles {
    ServiceFiles(const std::string& name, int domain_id, std::optional<double> threshold,
                 const std::string& extra_yaml = "")
        : dir(scratch_dir("float-service-" + name)), domain(domain_id) {
        experts = write_synthetic_library(dir + "/experts", shape);
        state_file = dir + "/calibration.yaml";
        if (threshold) {
            std::ofstream(state_file) << fmt::format(
                "format: armada-float-calibration\nversion: 1\ncalibrations:\n"
                "  - {{task: pick, policy_version: v1, detector: float, delta: 0, successes: [{:.17g}]}}\n",
                *threshold);
        }
        config = dir + "/float.yaml";
        std::ofstream(config) << fmt::format(
            "dds: {{domain_id: {}, profile: loopback-udp}}\n"
            "calibration: {{state_file: {}}}\n"
            "libraries:\n  - {{task: pick, policy_version: v1, path: {}}}\n{}",
            domain, state_file, experts, extra_yaml);
    }

    std::unique_ptr<Process> serve() const {
        return std::make_unique<Process>(armada_binary(),
                                         std::vector<std::string>{"float", "serve", "--config", config, "--json"});
    }

    // A rollout as a .npy for `armada float feed`.
    std::string rollout(const std::string& name, int steps, int diverge_at, unsigned seed) const {
        const std::string path = dir + "/" + name + ".npy";
        REQUIRE(float_core::write_npy(path, synthetic_rollout(shape, steps, diverge_at, seed)).ok());
        return path;
    }

    std::unique_ptr<Process> feed(const std::string& robot, const std::string& rollout_path, double rate_hz,
                                  std::vector<std::string> extra = {}) const {
        std::vector<std::string> args{"float",     "feed",
                                      "--robot",   robot,
                                      "--task",    "pick",
                                      "--rollout", rollout_path,
                                      "--rate",    fmt::format("{}", rate_hz),
                                      "--domain",  std::to_string(domain)};
        args.insert(args.end(), extra.begin(), extra.end());
        return std::make_unique<Process>(armada_binary(), args);
    }

    SyntheticShape shape;
    std::string dir;
    int domain;
    std::string experts;
    std::string state_file;
    std::string config;
};

// `armada float eval` on the same rollout: the reference numbers.
inline nlohmann::json offline_eval(const ServiceFiles& files, const std::string& rollout,
                                   std::optional<double> threshold) {
    std::vector<std::string> args{"float", "eval", "--experts", files.experts, "--rollout", rollout, "--json"};
    if (threshold) {
        args.insert(args.end(), {"--threshold", fmt::format("{:.17g}", *threshold)});
    }
    const auto result = run_armada(args, std::chrono::seconds(60));
    INFO(result.err);
    REQUIRE(result.exit_code == 0);
    return nlohmann::json::parse(result.out);
}

}  // namespace armada::test
