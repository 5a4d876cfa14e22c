#pragma once

// `armada dispatch`'s configuration (docs/configuration.md, "dispatch").

#include <array>
#include <string>
#include <vector>

#include "armada/config/common_settings.hpp"
#include "armada/config/yaml_reader.hpp"

namespace armada::config {

// How waiting requests are ranked (docs/dispatch.md).
enum class DispatchPolicy { fifo, margin, ageing, fleet_dagger };
inline constexpr std::array<Choice<DispatchPolicy>, 4> dispatch_policies{
    {{"fifo", DispatchPolicy::fifo},
     {"margin", DispatchPolicy::margin},
     {"ageing", DispatchPolicy::ageing},
     {"fleet_dagger", DispatchPolicy::fleet_dagger}}};

struct DispatchConfig {
    CommonSettings common;
    std::string dispatcher_id = "dispatch";
    DispatchPolicy policy = DispatchPolicy::fifo;
    double ageing_per_s = 0.01;   // priority gained per second waited (ageing)
    double ack_timeout_s = 5.0;   // unacknowledged assignments are revoked after this
    int ownership_strength = 10;  // the hot standby runs with a lower strength
    // A hot standby names the dispatcher it stands in for; empty: this one is primary.
    std::string standby_for;
    double takeover_after_s = 2.5;    // standby: the primary's heartbeat this old means gone
    double recovery_window_s = 1.0;   // after a start: collect the durable state before deciding
    double republish_period_s = 1.0;  // live assignments again (the topic's deadline is 3 s)
    std::vector<std::string> robots;  // robots served; empty: any
    std::vector<std::string> tasks;   // tasks served; empty: any
};

Result<DispatchConfig> load_dispatch_config(const std::string& path);

}  // namespace armada::config
