#include "armada/dds/locators.hpp"

#include <fastrtps/utils/IPLocator.h>
#include <fmt/format.h>

namespace armada::dds {

namespace {

using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

std::string locator_text(const Locator_t& locator) {
    switch (locator.kind) {
        case LOCATOR_KIND_UDPv4: return fmt::format("UDPv4:{}:{}", IPLocator::toIPv4string(locator), locator.port);
        case LOCATOR_KIND_UDPv6: return fmt::format("UDPv6:{}:{}", IPLocator::toIPv6string(locator), locator.port);
        case LOCATOR_KIND_TCPv4: return fmt::format("TCPv4:{}:{}", IPLocator::toIPv4string(locator), locator.port);
        case LOCATOR_KIND_SHM: return fmt::format("SHM:{}", locator.port);
        default: return fmt::format("kind {}:{}", locator.kind, locator.port);
    }
}

bool stays_on_host(const Locator_t& locator) {
    if (locator.kind == LOCATOR_KIND_SHM) {
        return true;
    }
    return locator.kind == LOCATOR_KIND_UDPv4 && IPLocator::toIPv4string(locator) == "127.0.0.1";
}

void add_list(LocatorReport& report, const eprosima::fastrtps::rtps::RemoteLocatorList& list, const char* what) {
    for (const auto& locator : list.unicast) {
        const std::string text = fmt::format("{} ({} unicast)", locator_text(locator), what);
        if (!stays_on_host(locator)) {
            report.violations.push_back(text);
        }
        report.locators.push_back(text);
    }
    for (const auto& locator : list.multicast) {
        const std::string text = fmt::format("{} ({} multicast)", locator_text(locator), what);
        report.violations.push_back(text);
        report.locators.push_back(text);
    }
}

}  // namespace

LocatorReport describe_locators(const eprosima::fastrtps::rtps::RemoteLocatorList& metatraffic,
                                const eprosima::fastrtps::rtps::RemoteLocatorList& user) {
    LocatorReport report;
    add_list(report, metatraffic, "metatraffic");
    add_list(report, user, "user");
    return report;
}

void LocatorObserver::on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                               eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    if (info.status != Status::DISCOVERED_PARTICIPANT) {
        return;
    }
    record({"participant " + info.info.m_participantName.to_string(),
            describe_locators(info.info.metatraffic_locators, info.info.default_locators)});
}

void LocatorObserver::on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                             eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) {
    using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
    if (info.status != Status::DISCOVERED_WRITER) {
        return;
    }
    record({"writer " + info.info.topicName().to_string(), describe_locators({}, info.info.remote_locators())});
}

void LocatorObserver::on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                              eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) {
    using Status = eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERY_STATUS;
    if (info.status != Status::DISCOVERED_READER) {
        return;
    }
    record({"reader " + info.info.topicName().to_string(), describe_locators({}, info.info.remote_locators())});
}

void LocatorObserver::record(DiscoveredEntity entity) {
    {
        std::lock_guard lock(mutex_);
        entities_.push_back(std::move(entity));
    }
    changed_.notify_all();
}

bool LocatorObserver::wait_for(std::size_t count, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return entities_.size() >= count; });
}

std::vector<DiscoveredEntity> LocatorObserver::entities() const {
    std::lock_guard lock(mutex_);
    return entities_;
}

}  // namespace armada::dds
