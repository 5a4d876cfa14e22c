// Every participant, writer and reader made through src/dds with the loopback
// profile announces only SHM and UDP on 127.0.0.1, and no multicast locator.
// An observer participant collects what the others announce in discovery.

#include <catch2/catch.hpp>

#include <fastrtps/utils/IPLocator.h>

#include "armada/dds/locators.hpp"
#include "armada/dds/participant.hpp"
#include "domains.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;

}  // namespace

TEST_CASE("loopback participants and their endpoints announce only host-local locators") {
    armada::dds::LocatorObserver observer;
    auto watcher = armada::dds::Participant::create(
        {armada::test::domain::locators_participants, "loopback", "observer", &observer});
    REQUIRE(watcher.ok());

    // Three participants, each with a writer and a reader of every topic.
    std::vector<std::shared_ptr<armada::dds::Participant>> participants;
    std::vector<std::shared_ptr<void>> endpoints;
    for (int i = 0; i < 3; ++i) {
        auto participant = armada::dds::Participant::create(
            {armada::test::domain::locators_participants, "loopback", "peer_" + std::to_string(i)});
        REQUIRE(participant.ok());
        armada::dds::for_each_topic_type([&]<class T>() {
            auto writer = participant.value()->template create_writer<T>();
            REQUIRE(writer.ok());
            endpoints.push_back(std::make_shared<armada::dds::Writer<T>>(std::move(writer).value()));
            auto reader = participant.value()->template create_reader<T>();
            REQUIRE(reader.ok());
            endpoints.push_back(std::make_shared<armada::dds::Reader<T>>(std::move(reader).value()));
        });
        participants.push_back(participant.value());
    }
    // 3 participants + 3 x 13 writers + 3 x 13 readers.
    REQUIRE(observer.wait_for(3 + 2 * 3 * 13, 30s));
    std::size_t locators = 0;
    std::vector<std::string> violations;
    for (const auto& entity : observer.entities()) {
        locators += entity.report.locators.size();
        for (const auto& violation : entity.report.violations) {
            violations.push_back(entity.name + ": " + violation);
            UNSCOPED_INFO(violations.back());
        }
    }
    CHECK(locators > 0);
    CHECK(violations.empty());
}

TEST_CASE("the locator check itself flags multicast and foreign addresses") {
    using eprosima::fastrtps::rtps::IPLocator;
    using eprosima::fastrtps::rtps::Locator_t;
    eprosima::fastrtps::rtps::RemoteLocatorList list;
    Locator_t lan;
    IPLocator::createLocator(LOCATOR_KIND_UDPv4, "192.0.2.7", 7410, lan);
    Locator_t multicast;
    IPLocator::createLocator(LOCATOR_KIND_UDPv4, "239.255.0.1", 7400, multicast);
    Locator_t loopback;
    IPLocator::createLocator(LOCATOR_KIND_UDPv4, "127.0.0.1", 7411, loopback);
    list.add_unicast_locator(lan);
    list.add_unicast_locator(loopback);
    list.add_multicast_locator(multicast);
    eprosima::fastrtps::rtps::RemoteLocatorList none;
    const auto report = armada::dds::describe_locators(list, none);
    CHECK(report.locators.size() == 3);
    REQUIRE(report.violations.size() == 2);
    CHECK(report.violations[0] == "UDPv4:192.0.2.7:7410 (metatraffic unicast)");
    CHECK(report.violations[1] == "UDPv4:239.255.0.1:7400 (metatraffic multicast)");
}
