// Every participant, writer and reader made through src/dds with the loopback
// profile announces only SHM and UDP on 127.0.0.1, and no multicast locator.
// An observer participant collects what the others announce in discovery.

#include <catch2/catch.hpp>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastrtps/utils/IPLocator.h>

#include <condition_variable>
#include <mutex>

#include "armada/dds/locators.hpp"
#include "armada/dds/participant.hpp"
#include "domains.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;

class DiscoveryObserver final : public fdds::DomainParticipantListener {
public:
    void on_participant_discovery(fdds::DomainParticipant*,
                                  eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
        using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
        if (info.status != Status::DISCOVERED_PARTICIPANT) {
            return;
        }
        record(info.info.m_participantName.to_string(),
               armada::dds::describe_locators(info.info.metatraffic_locators,
                                              info.info.default_locators));
    }

    void on_publisher_discovery(fdds::DomainParticipant*,
                                eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
        eprosima::fastrtps::rtps::RemoteLocatorList none;
        record("writer " + info.info.topicName().to_string(),
               armada::dds::describe_locators(none, info.info.remote_locators()));
    }

    void on_subscriber_discovery(fdds::DomainParticipant*,
                                 eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
        eprosima::fastrtps::rtps::RemoteLocatorList none;
        record("reader " + info.info.topicName().to_string(),
               armada::dds::describe_locators(none, info.info.remote_locators()));
    }

    bool wait_for(std::size_t entities, std::chrono::milliseconds timeout) {
        std::unique_lock lock(mutex_);
        return changed_.wait_for(lock, timeout, [&] { return seen_ >= entities; });
    }

    std::vector<std::string> violations() {
        std::lock_guard lock(mutex_);
        return violations_;
    }

    std::size_t locator_count() {
        std::lock_guard lock(mutex_);
        return locators_;
    }

private:
    void record(const std::string& who, const armada::dds::LocatorReport& report) {
        {
            std::lock_guard lock(mutex_);
            ++seen_;
            locators_ += report.locators.size();
            for (const auto& violation : report.violations) {
                violations_.push_back(who + ": " + violation);
            }
        }
        changed_.notify_all();
    }

    std::mutex mutex_;
    std::condition_variable changed_;
    std::size_t seen_ = 0;
    std::size_t locators_ = 0;
    std::vector<std::string> violations_;
};

}  // namespace

TEST_CASE("loopback participants and their endpoints announce only host-local locators") {
    DiscoveryObserver observer;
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
    CHECK(observer.locator_count() > 0);
    const auto violations = observer.violations();
    for (const auto& violation : violations) {
        UNSCOPED_INFO(violation);
    }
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
