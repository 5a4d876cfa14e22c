#include "armada/dds/heartbeat.hpp"

#include <unistd.h>

#include "armada/common/clock.hpp"

namespace armada::dds {

namespace {

std::string host_name() {
    char name[256] = {};
    if (gethostname(name, sizeof(name) - 1) != 0) {
        return "unknown";
    }
    return name;
}

}  // namespace

Heartbeat::Heartbeat(Writer<msg::ServiceStatus> writer, std::string service_id, std::string kind,
                     std::int64_t started_ns)
    : writer_(std::move(writer)) {
    status_.service_id(service_id.substr(0, msg::ID_MAX));
    status_.kind(kind);
    status_.host(host_name().substr(0, msg::ID_MAX));
    status_.pid(static_cast<std::uint32_t>(getpid()));
    status_.started_ns(started_ns);
}

Result<void> Heartbeat::publish(msg::ServiceState state, const std::string& message) {
    std::lock_guard lock(mutex_);
    msg::ServiceStatus s = status_;
    s.state(state);
    s.message(message.substr(0, msg::TEXT_MAX));
    s.heartbeat_count(++count_);
    s.stamp_ns(now_ns());
    return writer_.write(s);
}

void Heartbeat::flush(std::chrono::milliseconds timeout) {
    std::lock_guard lock(mutex_);
    (void)writer_.wait_for_acknowledgments(timeout);
}

}  // namespace armada::dds
