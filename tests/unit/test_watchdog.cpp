// The watchdog is fed only while every worker loop beats: a loop silent past
// the bound is named, the pings stop, and they start again when it runs.

#include <catch2/catch.hpp>

#include "armada/common/loop_watch.hpp"
#include "armada/common/systemd.hpp"

using namespace std::chrono_literals;

TEST_CASE("a worker loop silent past the bound stops the watchdog pings until it beats again") {
    armada::LoopWatch loops;
    const auto dispatch = loops.add("dispatch");
    const auto writer = loops.add("writer");
    const auto start = armada::LoopWatch::Clock::now();
    loops.beat(writer);
    std::optional<std::string> stalled;
    CHECK(armada::systemd::watchdog_round(loops, stalled, start));
    CHECK(armada::systemd::watchdog_round(loops, stalled, start + armada::systemd::stall_bound - 100ms));
    CHECK_FALSE(stalled);

    CHECK_FALSE(armada::systemd::watchdog_round(loops, stalled, start + armada::systemd::stall_bound + 1s));
    REQUIRE(stalled);
    CHECK(*stalled == "dispatch");  // silent the longest
    const auto stall = loops.stalled(armada::systemd::stall_bound, start + armada::systemd::stall_bound + 1s);
    REQUIRE(stall);
    CHECK(stall->silent >= armada::systemd::stall_bound);

    loops.beat(dispatch);
    loops.beat(writer);
    CHECK(armada::systemd::watchdog_round(loops, stalled, armada::LoopWatch::Clock::now()));
    CHECK_FALSE(stalled);
}
