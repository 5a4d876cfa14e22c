#include "armada/common/systemd.hpp"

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

void serve_until_shutdown(std::string_view status) {
    notify_ready(status);
    while (!Shutdown::wait_for(std::chrono::seconds(1))) {
        notify_watchdog();
    }
    notify_stopping();
}

}  // namespace armada::systemd
