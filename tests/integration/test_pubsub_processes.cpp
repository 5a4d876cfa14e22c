// A publisher process and a subscriber process exchange every topic type
// over the loopback profile (the `armada doctor` roles, as separate processes).

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "domains.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
using armada::test::Process;

void check_report(const nlohmann::json& report) {
    REQUIRE(report["topics"].size() == 21);
    for (const auto& topic : report["topics"]) {
        INFO(topic["topic"].get<std::string>());
        CHECK(topic["received"].get<bool>());
        CHECK(topic["intact"].get<bool>());
    }
    REQUIRE_FALSE(report["peers"].empty());
    for (const auto& peer : report["peers"]) {
        CHECK_FALSE(peer["locators"].empty());
        CHECK(peer["violations"].empty());
    }
    CHECK(report["ok"].get<bool>());
}

}  // namespace

TEST_CASE("separate publisher and subscriber processes exchange every topic type") {
    const std::string domain = std::to_string(armada::test::domain::pubsub_processes);
    Process subscriber(armada::test::armada_binary(),
                       {"doctor", "--role", "subscribe", "--domain", domain, "--timeout", "60", "--json"});
    Process publisher(armada::test::armada_binary(),
                      {"doctor", "--role", "publish", "--domain", domain, "--timeout", "90"});
    const auto code = subscriber.wait(90s);
    publisher.terminate();
    REQUIRE(code.has_value());
    INFO("subscriber stderr:\n" << subscriber.stderr_text());
    CHECK(*code == 0);
    check_report(nlohmann::json::parse(subscriber.stdout_text()));
    // The publisher stops cleanly on SIGTERM.
    const auto stopped = publisher.wait(60s);
    INFO("publisher exit " << (stopped ? std::to_string(*stopped) : std::string("still running")) << "; stderr:\n"
                           << publisher.stderr_text());
    CHECK(stopped == std::optional<int>(0));
}

TEST_CASE("armada doctor runs both roles and reports JSON") {
    const auto result = armada::test::run_armada(
        {"doctor", "--domain", std::to_string(armada::test::domain::doctor_json), "--timeout", "60", "--json"}, 90s);
    INFO(result.err);
    CHECK(result.exit_code == 0);
    const auto report = nlohmann::json::parse(result.out);
    CHECK(report["profile"] == "loopback");
    CHECK(report["domain_id"] == armada::test::domain::doctor_json);
    check_report(report);
}

TEST_CASE("armada doctor takes its domain from ARMADA_DOMAIN_ID") {
    const auto result =
        armada::test::run_armada({"doctor", "--timeout", "60"}, 90s,
                                 {"ARMADA_DOMAIN_ID=" + std::to_string(armada::test::domain::environment_domain)});
    INFO(result.err);
    CHECK(result.exit_code == 0);
    CHECK_THAT(result.out, Catch::Contains("OK: 21/21 topics intact over profile loopback on domain " +
                                           std::to_string(armada::test::domain::environment_domain)));
}
