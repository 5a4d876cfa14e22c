#pragma once

// A service's heartbeat on service_status: who it is (id, kind, host, pid,
// start time), its state and the latest notice, counted. Every service
// publishes the same way; safe to call from several threads.

#include <armada/msg/health.h>

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include "armada/dds/participant.hpp"

namespace armada::dds {

class Heartbeat {
public:
    Heartbeat(Writer<msg::ServiceStatus> writer, std::string service_id, std::string kind, std::int64_t started_ns);

    Result<void> publish(msg::ServiceState state, const std::string& message = {});
    // Before the participant goes: the last state reaches reliable readers.
    void flush(std::chrono::milliseconds timeout = std::chrono::seconds(2));

private:
    std::mutex mutex_;
    Writer<msg::ServiceStatus> writer_;
    msg::ServiceStatus status_;  // the fields that do not change
    std::uint64_t count_ = 0;
};

}  // namespace armada::dds
