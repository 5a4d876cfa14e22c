#pragma once

// The files of a simulated pick_place cell for fleet tests: 12 scripted
// demonstrations and their expert library, FLOAT calibrations for policy v1
// whose threshold is exactly 0.05 (a forced failure on MuJoCo alerts; so
// may a long success, whose λ grows about as fast) and for v2 at 5.0 (never
// alerts: robots that must finish undisturbed run v2), and float.yaml and
// dispatch.yaml for the given domain and DDS profile.

#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <fstream>
#include <string>

#include "process.hpp"

namespace armada::test {

inline void write_fleet_cell(const std::string& dir, int domain, const std::string& profile) {
    using namespace std::chrono_literals;
    REQUIRE(
        run_armada({"sim", "demos", "--task", "pick_place", "--count", "12", "--seed", "1", "--output", dir + "/demos"},
                   60s)
            .exit_code == 0);
    std::ofstream(dir + "/calibration.yaml")
        << "format: armada-float-calibration\nversion: 1\ncalibrations:\n"
           "  - {task: pick_place, policy_version: v1, detector: float, delta: 0, successes: [0.05]}\n"
           "  - {task: pick_place, policy_version: v2, detector: float, delta: 0, successes: [5.0]}\n";
    std::ofstream(dir + "/float.yaml") << fmt::format(
        "dds: {{domain_id: {}, profile: {}}}\ncalibration: {{state_file: {}/calibration.yaml}}\n"
        "libraries:\n  - {{task: pick_place, policy_version: v1, path: {}/demos/experts}}\n"
        "  - {{task: pick_place, policy_version: v2, path: {}/demos/experts}}\n",
        domain, profile, dir, dir, dir);
    std::ofstream(dir + "/dispatch.yaml") << fmt::format("dds: {{domain_id: {}, profile: {}}}\n", domain, profile);
}

}  // namespace armada::test
