#pragma once

// What a participant announces in discovery: its locators, as text, and
// whether they keep traffic on this host (SHM, or UDP on 127.0.0.1, no multicast).

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/common/RemoteLocators.hpp>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <vector>

namespace armada::dds {

struct LocatorReport {
    std::vector<std::string> locators;    // e.g. "UDPv4:127.0.0.1:7412 (metatraffic unicast)"
    std::vector<std::string> violations;  // locators that leave the host, or multicast ones
};

LocatorReport describe_locators(const eprosima::fastrtps::rtps::RemoteLocatorList& metatraffic,
                                const eprosima::fastrtps::rtps::RemoteLocatorList& user);

// One remote entity seen in discovery: "participant <name>", "writer <topic>"
// or "reader <topic>", with what it announced.
struct DiscoveredEntity {
    std::string name;
    LocatorReport report;
};

// A participant listener (ParticipantOptions::listener) that records the
// locators every discovered participant, writer and reader announces.
class LocatorObserver final : public eprosima::fastdds::dds::DomainParticipantListener {
public:
    void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                  eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
    void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
    void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                 eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;

    // Waits until `count` entities were discovered; false on timeout.
    bool wait_for(std::size_t count, std::chrono::milliseconds timeout);
    std::vector<DiscoveredEntity> entities() const;

private:
    void record(DiscoveredEntity entity);

    mutable std::mutex mutex_;
    std::condition_variable changed_;
    std::vector<DiscoveredEntity> entities_;
};

}  // namespace armada::dds
