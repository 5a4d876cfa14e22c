// `armada float eval` end to end: the numbers it prints are POT's, the alert
// and rewind follow the rules, and bad input exits 2 naming the file.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <fstream>

#include "process.hpp"

namespace {

using namespace std::chrono_literals;

nlohmann::json reference_case(const std::string& name) {
    std::ifstream in(std::string(ARMADA_FLOAT_REFERENCE_DIR) + "/cases.json");
    const auto all = nlohmann::json::parse(in);
    for (const auto& c : all["cases"]) {
        if (c["name"] == name) {
            return c;
        }
    }
    FAIL("no reference case " << name);
    return {};
}

double minimum(const nlohmann::json& values) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& v : values) {
        best = std::min(best, v.get<double>());
    }
    return best;
}

}  // namespace

TEST_CASE("float eval prints POT's lambda(t) and the first alert with its rewind step") {
    const auto c = reference_case("trajectory_eps0.1");
    const std::string dir = c["dir"].get<std::string>();
    const double threshold = 0.05;
    for (const bool reference : {false, true}) {
        std::vector<std::string> args{"float",          "eval",      "--experts",
                                      dir + "/experts", "--rollout", dir + "/rollout.npy",
                                      "--threshold",    "0.05",      "--json"};
        if (reference) {
            args.push_back("--reference");
        }
        const auto result = armada::test::run_armada(args, 120s);
        INFO(result.err);
        REQUIRE(result.exit_code == 0);
        const auto out = nlohmann::json::parse(result.out);
        const auto& evaluations = out["evaluations"];
        REQUIRE(evaluations.size() == c["steps"].get<std::size_t>());
        int expected_alert = 0;
        for (std::size_t t = 0; t < evaluations.size(); ++t) {
            const double pot = minimum(reference ? c["partial"][t] : c["partial_converged"][t]);
            const double ours = evaluations[t]["index"].get<double>();
            INFO("step " << t + 1 << (reference ? " reference" : " fast"));
            if (reference) {
                CHECK(std::abs(ours - pot) <= 1e-6 * pot);
            } else {
                CHECK(std::abs(ours - pot) < 1e-4);
            }
            if (expected_alert == 0 && ours > threshold) {
                expected_alert = static_cast<int>(t + 1);
            }
        }
        REQUIRE(expected_alert > 0);
        REQUIRE(out["alert"].is_object());
        CHECK(out["alert"]["step"] == expected_alert);
        // t* = the latest earlier step with lambda <= 0.2 lambda(t0), else 0.
        const double limit = 0.2 * out["alert"]["index"].get<double>();
        int expected_rewind = 0;
        for (int t = expected_alert - 1; t >= 1; --t) {
            if (evaluations[static_cast<std::size_t>(t - 1)]["index"].get<double>() <= limit) {
                expected_rewind = t;
                break;
            }
        }
        CHECK(out["alert"]["rewind_step"] == expected_rewind);
    }
}

TEST_CASE("float eval without a threshold says that no alert is possible") {
    const auto c = reference_case("random_small_eps0.1");
    const std::string dir = c["dir"].get<std::string>();
    const auto result = armada::test::run_armada(
        {"float", "eval", "--experts", dir + "/experts", "--rollout", dir + "/rollout.npy"}, 60s);
    CHECK(result.exit_code == 0);
    CHECK_THAT(result.out, Catch::Contains("no threshold"));
}

TEST_CASE("float eval takes the threshold from a calibration file") {
    const auto c = reference_case("random_small_eps0.1");
    const std::string dir = c["dir"].get<std::string>();
    const std::string calibration = armada::test::scratch_dir("eval-calibration") + "/calibration.yaml";
    std::ofstream(calibration) << "format: armada-float-calibration\nversion: 1\ncalibrations:\n"
                                  "  - {task: pick_place, policy_version: v1, delta: 0, successes: [0.5, 0.25]}\n";
    const auto result = armada::test::run_armada({"float", "eval", "--experts", dir + "/experts", "--rollout",
                                                  dir + "/rollout.npy", "--calibration", calibration, "--json"},
                                                 60s);
    INFO(result.err);
    REQUIRE(result.exit_code == 0);
    CHECK(nlohmann::json::parse(result.out)["threshold"] == 0.5);
}

TEST_CASE("float eval refuses bad input with exit code 2 and the file named") {
    const std::string dir = armada::test::scratch_dir("eval-bad");
    std::ofstream(dir + "/rollout.npy") << "not numpy";
    const auto c = reference_case("random_small_eps0.1");
    const auto bad_rollout = armada::test::run_armada(
        {"float", "eval", "--experts", c["dir"].get<std::string>() + "/experts", "--rollout", dir + "/rollout.npy"},
        60s);
    CHECK(bad_rollout.exit_code == 2);
    CHECK_THAT(bad_rollout.err, Catch::Contains(dir + "/rollout.npy: not a .npy file (bad magic)"));
    const auto no_experts = armada::test::run_armada(
        {"float", "eval", "--experts", dir + "/missing", "--rollout", dir + "/rollout.npy"}, 60s);
    CHECK(no_experts.exit_code == 2);
    CHECK_THAT(no_experts.err, Catch::Contains("expert library folder does not exist"));
    CHECK(armada::test::run_armada({"float", "eval"}, 20s).exit_code == 2);
}
