#pragma once

// Readiness and watchdog for services run by systemd with Type=notify
// (sd_notify(3)); outside systemd (no NOTIFY_SOCKET) every call does nothing.

#include <chrono>
#include <optional>
#include <string_view>

namespace armada::systemd {

void notify_ready(std::string_view status = {});
void notify_status(std::string_view status);
void notify_stopping();
void notify_watchdog();
// The interval systemd expects watchdog pings within (WatchdogSec=), if enabled for this process.
std::optional<std::chrono::microseconds> watchdog_interval();

// A service's life once it has started: ready with `status`, a watchdog ping
// every second until SIGINT or SIGTERM (Shutdown::install() first), stopping.
void serve_until_shutdown(std::string_view status);

}  // namespace armada::systemd
