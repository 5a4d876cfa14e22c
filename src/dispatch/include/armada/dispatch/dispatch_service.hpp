#pragma once

// `armada dispatch`: the queue topics in, assignments out. DDS callbacks only
// enqueue; one loop thread owns the Dispatcher, so decisions are sequential.
// A standby (standby_for) mirrors the primary's assignments with a lower
// ownership strength and starts deciding when the primary's heartbeat stops.

#include <memory>

#include <armada/msg/fleet.h>

#include "armada/common/loop_watch.hpp"
#include "armada/common/result.hpp"
#include "armada/config/dispatch_config.hpp"

namespace armada::dispatch {

class DispatchService {
public:
    static Result<std::unique_ptr<DispatchService>> start(const config::DispatchConfig& config);
    ~DispatchService();
    DispatchService(const DispatchService&) = delete;
    DispatchService& operator=(const DispatchService&) = delete;

    void stop();
    msg::DispatchStatus status() const;
    // Samples refused for claiming another sender than their writer's partition (dds/sources.hpp).
    std::uint64_t forged_samples() const;

    // Its worker loops' beats, for the watchdog (systemd::serve_until_shutdown).
    const LoopWatch& loops() const;

    class Impl;

private:
    explicit DispatchService(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::dispatch
