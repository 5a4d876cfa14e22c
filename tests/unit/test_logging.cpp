// One log format for every service: UTC timestamp, level, component/instance.

#include <catch2/catch.hpp>

#include <spdlog/spdlog.h>

#include <unistd.h>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>

#include "armada/common/logging.hpp"
#include "process.hpp"

namespace {

// Runs `log` with stderr redirected to a file and returns what it printed.
template <class F>
std::string capture_stderr(F&& log) {
    const std::string path = armada::test::scratch_dir("logging") + "/stderr.txt";
    std::fflush(stderr);
    const int saved = dup(STDERR_FILENO);
    REQUIRE(std::freopen(path.c_str(), "w", stderr) != nullptr);
    log();
    spdlog::default_logger()->flush();
    std::fflush(stderr);
    dup2(saved, STDERR_FILENO);
    close(saved);
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

}  // namespace

TEST_CASE("log lines carry timestamp, level, component and instance id") {
    const std::string text = capture_stderr([] {
        armada::logging::init({"robot", "robot_3", spdlog::level::info});
        spdlog::info("episode {} started", 12);
        spdlog::debug("not shown at info");
    });
    const std::regex line(
        R"(^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}\.\d{3}Z info +\[robot/robot_3\] episode 12 started\n$)");
    CHECK(std::regex_match(text, line));
    armada::logging::init({});
}

TEST_CASE("log levels parse, and an unknown one is named") {
    CHECK(armada::logging::parse_level("debug").value() == spdlog::level::debug);
    CHECK(armada::logging::parse_level("warn").value() == spdlog::level::warn);
    auto bad = armada::logging::parse_level("loud");
    REQUIRE_FALSE(bad.ok());
    CHECK(bad.error().message ==
          "unknown log level 'loud' (expected trace, debug, info, warn, error, critical or off)");
}
