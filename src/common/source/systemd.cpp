#include "armada/common/systemd.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include <cstdint>
#include <string>

#include "armada/common/shutdown.hpp"

namespace armada::systemd {

namespace {

void notify(const std::string& state) {
    (void)sd_notify(0, state.c_str());
}

}  // namespace

void notify_ready(std::string_view status) {
    notify(status.empty() ? "READY=1" : "READY=1\nSTATUS=" + std::string(status));
}

void notify_status(std::string_view status) {
    notify("STATUS=" + std::string(status));
}

void notify_stopping() {
    notify("STOPPING=1");
}

void notify_watchdog() {
    notify("WATCHDOG=1");
}

std::optional<std::chrono::microseconds> watchdog_interval() {
    std::uint64_t usec = 0;
    if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
        return std::chrono::microseconds(usec);
    }
    return std::nullopt;
}

bool watchdog_round(const LoopWatch& loops, std::optional<std::string>& stalled, LoopWatch::Clock::time_point now) {
    const auto stall = loops.stalled(stall_bound, now);
    if (stall && stalled != stall->loop) {
        spdlog::error(
            "the {} loop has not run for {:.1f} s: the watchdog is no longer fed (under systemd the "
            "service is restarted)",
            stall->loop, static_cast<double>(stall->silent.count()) / 1000.0);
        notify_status(fmt::format("stalled: {} loop", stall->loop));
    } else if (!stall && stalled) {
        spdlog::info("the {} loop runs again", *stalled);
    }
    stalled = stall ? std::optional<std::string>(stall->loop) : std::nullopt;
    return !stall;
}

void serve_until_shutdown(std::string_view status, const LoopWatch* loops) {
    notify_ready(status);
    std::optional<std::string> stalled;
    while (!Shutdown::wait_for(std::chrono::seconds(1))) {
        const bool was_stalled = stalled.has_value();
        if (loops == nullptr || watchdog_round(*loops, stalled)) {
            if (was_stalled) {
                notify_status(status);
            }
            notify_watchdog();
        }
    }
    notify_stopping();
}

}  // namespace armada::systemd
