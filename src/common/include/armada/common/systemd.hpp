#pragma once

// Readiness and watchdog for services run by systemd with Type=notify
// (sd_notify(3)); outside systemd (no NOTIFY_SOCKET) every call does nothing.

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

#include "armada/common/loop_watch.hpp"

namespace armada::systemd {

void notify_ready(std::string_view status = {});
void notify_status(std::string_view status);
void notify_stopping();
void notify_watchdog();
// The interval systemd expects watchdog pings within (WatchdogSec=), if enabled for this process.
std::optional<std::chrono::microseconds> watchdog_interval();

// A service's life once it has started: ready with `status`, a watchdog ping
// every second until SIGINT or SIGTERM (Shutdown::install() first), stopping.
// With `loops`, a ping only while every worker loop beat within
// stall_bound: a stalled loop is logged (once, and again when it runs) and
// the watchdog goes unfed, so systemd restarts the service (WatchdogSec=
// later). Loops beat at least once a second idle and once per batch busy;
// the bound leaves room for a long batch, a slow disk or a library loading.
inline constexpr std::chrono::milliseconds stall_bound{30000};
void serve_until_shutdown(std::string_view status, const LoopWatch* loops = nullptr);

// One round of the above: whether to ping now; `stalled` remembers what was logged.
bool watchdog_round(const LoopWatch& loops, std::optional<std::string>& stalled,
                    LoopWatch::Clock::time_point now = LoopWatch::Clock::now());

}  // namespace armada::systemd
