#pragma once

// The `armada doctor` exchange: one process publishes a known sample of every
// topic type, another subscribes and checks that each arrives intact, and
// reports what every discovered peer announces as locators. It proves that DDS
// works between processes on this host with the chosen profile.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/dds/participant.hpp"

namespace armada::dds {

constexpr std::uint32_t self_check_seed = 7;

struct TopicCheck {
    std::string topic;
    bool received = false;
    bool intact = false;  // equal to example_sample<T>(self_check_seed)
    double age_ms = -1;   // source timestamp to reception of the first sample (historical
                          // samples of transient-local topics are older than the match)
};

struct PeerCheck {
    std::string name;
    std::vector<std::string> locators;
    std::vector<std::string> violations;  // locators that leave the host or multicast
};

struct SelfCheckReport {
    std::vector<TopicCheck> topics;
    std::vector<PeerCheck> peers;
    bool all_received() const;
};

// Publishes every example sample every `period` until Shutdown or `duration` passes.
Result<void> run_self_check_publisher(const ParticipantOptions& options, std::chrono::milliseconds duration,
                                      std::chrono::milliseconds period);

// Subscribes to every topic until each example arrived or the timeout passed.
Result<SelfCheckReport> run_self_check_subscriber(const ParticipantOptions& options, std::chrono::milliseconds timeout);

}  // namespace armada::dds
