#pragma once

// What a participant announces in discovery: its locators, as text, and
// whether they keep traffic on this host (SHM, or UDP on 127.0.0.1, no multicast).

#include <fastdds/rtps/common/RemoteLocators.hpp>

#include <string>
#include <vector>

namespace armada::dds {

struct LocatorReport {
    std::vector<std::string> locators;  // e.g. "UDPv4:127.0.0.1:7412 (metatraffic unicast)"
    std::vector<std::string> violations;  // locators that leave the host, or multicast ones
};

LocatorReport describe_locators(const eprosima::fastrtps::rtps::RemoteLocatorList& metatraffic,
                                const eprosima::fastrtps::rtps::RemoteLocatorList& user);

}  // namespace armada::dds
