#include "armada/dds/locators.hpp"

#include <fastrtps/utils/IPLocator.h>
#include <fmt/format.h>

namespace armada::dds {

namespace {

using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

std::string locator_text(const Locator_t& locator) {
    switch (locator.kind) {
        case LOCATOR_KIND_UDPv4:
            return fmt::format("UDPv4:{}:{}", IPLocator::toIPv4string(locator), locator.port);
        case LOCATOR_KIND_UDPv6:
            return fmt::format("UDPv6:{}:{}", IPLocator::toIPv6string(locator), locator.port);
        case LOCATOR_KIND_TCPv4:
            return fmt::format("TCPv4:{}:{}", IPLocator::toIPv4string(locator), locator.port);
        case LOCATOR_KIND_SHM:
            return fmt::format("SHM:{}", locator.port);
        default:
            return fmt::format("kind {}:{}", locator.kind, locator.port);
    }
}

bool stays_on_host(const Locator_t& locator) {
    if (locator.kind == LOCATOR_KIND_SHM) {
        return true;
    }
    return locator.kind == LOCATOR_KIND_UDPv4 && IPLocator::toIPv4string(locator) == "127.0.0.1";
}

void add_list(LocatorReport& report, const eprosima::fastrtps::rtps::RemoteLocatorList& list,
              const char* what) {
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

}  // namespace armada::dds
