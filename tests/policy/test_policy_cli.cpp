// `armada policy` end to end as users run it: demonstrations as a
// ReplayBuffer, training, info and a closed-loop evaluation, and bad input
// refused with exit code 2 and the argument named.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <fstream>
#include <string>
#include <vector>

#include "process.hpp"

using namespace std::chrono_literals;
using armada::test::run_armada;

TEST_CASE("armada policy trains from sim demos --zarr, describes and evaluates the file") {
    const std::string dir = armada::test::scratch_dir("policy-cli");
    const auto demos = run_armada({"sim", "demos", "--task", "push", "--count", "3", "--output", dir + "/demos",
                                   "--zarr", dir + "/demos.zarr", "--json"},
                                  120s);
    REQUIRE(demos.exit_code == 0);
    CHECK(nlohmann::json::parse(demos.out)["zarr"] == dir + "/demos.zarr");
    const auto train = run_armada({"policy",          "train",
                                   "--data",          dir + "/demos.zarr",
                                   "--output",        dir + "/push.pt",
                                   "--task",          "push",
                                   "--version",       "v3",
                                   "--embedding-dim", "16",
                                   "--image-size",    "16",
                                   "--channels",      "8",
                                   "--modes",         "2",
                                   "--epochs",        "2",
                                   "--threads",       "1",
                                   "--json"},
                                  300s);
    INFO(train.err);
    REQUIRE(train.exit_code == 0);
    const auto trained = nlohmann::json::parse(train.out);
    CHECK(trained["training"]["epochs"] == 2);
    CHECK(trained["training"]["episodes"] == 3);

    const auto info = run_armada({"policy", "info", dir + "/push.pt", "--json"}, 60s);
    REQUIRE(info.exit_code == 0);
    const auto described = nlohmann::json::parse(info.out);
    CHECK(described["embedding_dim"] == 16);
    CHECK(described["metadata"]["version"] == "v3");
    CHECK(described["metadata"]["task"] == "push");

    const auto eval = run_armada({"policy", "eval", "--policy", dir + "/push.pt", "--task", "push", "--episodes", "2",
                                  "--max-steps", "20", "--json"},
                                 120s);
    REQUIRE(eval.exit_code == 0);
    const auto evaluated = nlohmann::json::parse(eval.out);
    CHECK(evaluated["episodes"] == 2);
    CHECK(evaluated["mean_steps"].get<double>() <= 20.0);
    CHECK(evaluated["inference_ms"]["median"].get<double>() > 0.0);
    CHECK(evaluated["success_rate"]["low"].get<double>() <= evaluated["success_rate"]["high"].get<double>());

    // Fine-tuning records its parent.
    // Fine-tuning on the aggregated data (here the same buffer twice) records its parent and its data.
    const auto tune = run_armada(
        {"policy", "train", "--data", dir + "/demos.zarr", dir + "/demos.zarr", "--output", dir + "/push-v4.pt",
         "--init", dir + "/push.pt", "--version", "v4", "--epochs", "1", "--threads", "1", "--json"},
        300s);
    REQUIRE(tune.exit_code == 0);
    CHECK(nlohmann::json::parse(tune.out)["training"]["episodes"] == 6);
    const auto child = run_armada({"policy", "info", dir + "/push-v4.pt", "--json"}, 60s);
    REQUIRE(child.exit_code == 0);
    const auto lineage = nlohmann::json::parse(child.out)["metadata"]["lineage"];
    CHECK(lineage["parent"] == dir + "/push.pt");
    CHECK(lineage["parent_version"] == "v3");
    const auto data = nlohmann::json::parse(child.out)["metadata"]["trained_on"];
    CHECK(data == nlohmann::json::array({dir + "/demos.zarr", dir + "/demos.zarr"}));
    const auto text = run_armada({"policy", "info", dir + "/push-v4.pt"}, 60s);
    CHECK(text.out.find("trained on " + dir + "/demos.zarr + " + dir + "/demos.zarr") != std::string::npos);
}

TEST_CASE("armada policy refuses bad files and arguments with exit code 2, naming them") {
    const std::string dir = armada::test::scratch_dir("policy-cli-bad");
    const auto no_data = run_armada({"policy", "train", "--data", dir + "/none.zarr", "--output", dir + "/p.pt"}, 60s);
    CHECK(no_data.exit_code == 2);
    CHECK_THAT(no_data.err, Catch::Contains("--data"));
    std::ofstream(dir + "/garbage.pt") << "garbage";
    const auto info = run_armada({"policy", "info", dir + "/garbage.pt"}, 60s);
    CHECK(info.exit_code == 2);
    CHECK_THAT(info.err, Catch::Contains("garbage.pt"));
    const auto eval = run_armada({"policy", "eval", "--policy", dir + "/garbage.pt", "--task", "stack"}, 60s);
    CHECK(eval.exit_code == 2);
    CHECK_THAT(eval.err, Catch::Contains("--task"));
    const auto help = run_armada({"policy", "--help"}, 30s);
    CHECK(help.exit_code == 0);
    CHECK_THAT(help.out, Catch::Contains("train"));
}

TEST_CASE("armada policy eval runs in the engine its policy was trained in, and asks for --engine when it names none") {
    const std::string dir = armada::test::scratch_dir("policy-cli-engine");
    const auto demos = run_armada({"sim", "demos", "--task", "push", "--engine", "planar", "--count", "2", "--output",
                                   dir + "/demos", "--zarr", dir + "/demos.zarr"},
                                  120s);
    REQUIRE(demos.exit_code == 0);
    const auto train = [&](const std::string& policy) {
        return run_armada({"policy",          "train", "--data",       dir + "/demos.zarr",
                           "--output",        policy,  "--task",       "push",
                           "--embedding-dim", "16",    "--image-size", "16",
                           "--channels",      "8",     "--modes",      "2",
                           "--epochs",        "1",     "--threads",    "1"},
                          300s);
    };
    const auto eval = [&](const std::string& policy, std::vector<std::string> more = {}) {
        std::vector<std::string> args{"policy",     "eval", "--policy",    policy, "--task", "push",
                                      "--episodes", "1",    "--max-steps", "5",    "--json"};
        args.insert(args.end(), more.begin(), more.end());
        return run_armada(args, 120s);
    };
    REQUIRE(train(dir + "/planar.pt").exit_code == 0);
    const auto trained_planar = eval(dir + "/planar.pt");
    REQUIRE(trained_planar.exit_code == 0);
    CHECK(nlohmann::json::parse(trained_planar.out)["engine"] == "planar");

    // Data without engine tags (exported robot data, older files) trains a policy that names no engine.
    const std::string tags_file = dir + "/demos.zarr/meta/.zattrs";
    nlohmann::json tags = nlohmann::json::parse(std::ifstream(tags_file));
    for (auto& episode : tags["episodes"]) episode.erase("engine");
    std::ofstream(tags_file) << tags.dump();
    REQUIRE(train(dir + "/unknown.pt").exit_code == 0);
    const auto refused = eval(dir + "/unknown.pt");
    CHECK(refused.exit_code == 2);
    CHECK_THAT(refused.err, Catch::Contains("unknown.pt") && Catch::Contains("--engine"));
    const auto told = eval(dir + "/unknown.pt", {"--engine", "planar"});
    REQUIRE(told.exit_code == 0);
    CHECK(nlohmann::json::parse(told.out)["engine"] == "planar");
}
