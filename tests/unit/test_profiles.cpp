// Profile loading and the content of the shipped Fast DDS XML files. Only
// parsing here: no participant is created with lan.xml or discovery-client.xml.

#include <catch2/catch.hpp>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <fstream>

#include "armada/dds/profiles.hpp"
#include "armada/dds/topics.hpp"
#include "process.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::xmlparser::XMLP_ret;
using eprosima::fastrtps::xmlparser::XMLProfileManager;

fdds::DomainParticipantQos participant_qos(const std::string& profile) {
    auto choice = armada::dds::resolve_profile(profile);
    REQUIRE(choice.ok());
    REQUIRE(armada::dds::load_profiles(choice.value()).ok());
    fdds::DomainParticipantQos qos;
    REQUIRE(fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
                choice->participant_profile, qos) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    return qos;
}

}  // namespace

TEST_CASE("profile names resolve to the shipped files") {
    auto loopback = armada::dds::resolve_profile("loopback");
    REQUIRE(loopback.ok());
    CHECK(loopback->xml_file.filename() == "loopback.xml");
    CHECK(loopback->participant_profile == "armada_loopback");
    CHECK(armada::dds::resolve_profile("lan")->participant_profile == "armada_lan");
    CHECK(armada::dds::resolve_profile("discovery-client")->participant_profile == "armada_discovery_client");
    CHECK(armada::dds::resolve_profile("/etc/armada/site.xml")->participant_profile == "armada_participant");
    auto unknown = armada::dds::resolve_profile("wifi");
    REQUIRE_FALSE(unknown.ok());
    CHECK(unknown.error().message ==
          "unknown DDS profile 'wifi' (expected loopback, loopback-udp, loopback-long-lease, lan, discovery-client or "
          "a path to an "
          "XML file)");
}

TEST_CASE("fault timings read each profile's participant lease: 4 s on loopback, 10 s on a LAN and its loopback twin") {
    using std::chrono::seconds;
    CHECK(armada::dds::participant_lease("loopback").value() == seconds(4));
    CHECK(armada::dds::participant_lease("loopback-udp").value() == seconds(4));
    CHECK(armada::dds::participant_lease("lan").value() == seconds(10));
    CHECK(armada::dds::participant_lease("discovery-client").value() == seconds(10));
    CHECK(armada::dds::participant_lease("loopback-long-lease").value() == seconds(10));
    CHECK_FALSE(armada::dds::participant_lease("wifi").ok());
    CHECK(armada::dds::participant_lease_or_default("wifi") == seconds(4));
    // Only on this host, like the others of its file.
    const auto qos = participant_qos("loopback-long-lease");
    REQUIRE(qos.transport().user_transports.size() == 1);
    auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(
        qos.transport().user_transports.front());
    REQUIRE(udp);
    CHECK(udp->interfaceWhiteList == std::vector<std::string>{"127.0.0.1"});
}

TEST_CASE("the loopback profile keeps every transport on this host") {
    const auto qos = participant_qos("loopback");
    CHECK_FALSE(qos.transport().use_builtin_transports);
    REQUIRE(qos.transport().user_transports.size() == 2);
    bool has_shm = false;
    bool has_udp = false;
    for (const auto& transport : qos.transport().user_transports) {
        if (auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(transport)) {
            has_udp = true;
            CHECK(udp->interfaceWhiteList == std::vector<std::string>{"127.0.0.1"});
            CHECK(udp->maxInitialPeersRange >= 20);
        }
        if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(transport)) {
            has_shm = true;
        }
    }
    CHECK(has_shm);
    CHECK(has_udp);
    const auto& builtin = qos.wire_protocol().builtin;
    CHECK(builtin.metatrafficMulticastLocatorList.empty());
    REQUIRE(builtin.initialPeersList.size() == 1);
    CHECK(IPLocator::toIPv4string(*builtin.initialPeersList.begin()) == "127.0.0.1");
    for (const auto& locator : builtin.metatrafficUnicastLocatorList) {
        CHECK(IPLocator::toIPv4string(locator) == "127.0.0.1");
    }
    CHECK(qos.wire_protocol().default_multicast_locator_list.empty());
    CHECK(builtin.discovery_config.leaseDuration.seconds <= 5);
}

TEST_CASE("the lan and discovery-client profiles parse") {
    const auto lan = participant_qos("lan");
    CHECK_FALSE(lan.transport().use_builtin_transports);
    CHECK(lan.transport().user_transports.size() == 2);

    const auto client = participant_qos("discovery-client");
    CHECK(client.wire_protocol().builtin.discovery_config.discoveryProtocol ==
          eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT);
    CHECK(client.wire_protocol().builtin.discovery_config.m_DiscoveryServers.size() == 1);
}

TEST_CASE("default participant QoS is read only after load_profiles") {
    // load_profiles() ran in participant_qos(); the factory now reports the
    // XML-aware defaults instead of the compiled-in ones.
    (void)participant_qos("loopback");
    fdds::DomainParticipantQos defaults;
    CHECK(fdds::DomainParticipantFactory::get_instance()->get_default_participant_qos(defaults) ==
          eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
}

TEST_CASE("a profile file that does not exist, or lacks the participant profile, is named") {
    auto missing = armada::dds::resolve_profile("/nonexistent/site.xml");
    REQUIRE(missing.ok());
    auto loaded = armada::dds::load_profiles(missing.value());
    REQUIRE_FALSE(loaded.ok());
    CHECK(loaded.error().message == "Fast DDS profile file /nonexistent/site.xml does not exist");

    const std::string path = armada::test::scratch_dir("profiles") + "/site.xml";
    std::ofstream(path) << R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><profiles>
<participant profile_name="someone_else"><rtps/></participant>
</profiles></dds>
)";
    auto other = armada::dds::resolve_profile(path);
    REQUIRE(other.ok());
    auto without = armada::dds::load_profiles(other.value());
    REQUIRE_FALSE(without.ok());
    CHECK(without.error().message == "profile file " + path + " defines no participant profile 'armada_participant'");
}

TEST_CASE("a malformed profile file is refused") {
    const std::string path = armada::test::scratch_dir("profiles-bad") + "/broken.xml";
    std::ofstream(path) << "<dds><profiles><participant profile_name=\"x\">";
    auto choice = armada::dds::resolve_profile(path);
    REQUIRE(choice.ok());
    auto loaded = armada::dds::load_profiles(choice.value());
    REQUIRE_FALSE(loaded.ok());
    CHECK_THAT(loaded.error().message, Catch::StartsWith("Fast DDS rejected the profile file " + path));
}

TEST_CASE("qos.xml has a compatible writer and reader profile for every topic") {
    (void)participant_qos("loopback");
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    (void)factory;
    for (const auto& topic : armada::dds::topic_catalogue()) {
        INFO("topic " << topic.name);
        eprosima::fastrtps::PublisherAttributes writer;
        eprosima::fastrtps::SubscriberAttributes reader;
        REQUIRE(XMLProfileManager::fillPublisherAttributes(topic.profile + ".writer", writer, false) ==
                XMLP_ret::XML_OK);
        REQUIRE(XMLProfileManager::fillSubscriberAttributes(topic.profile + ".reader", reader, false) ==
                XMLP_ret::XML_OK);
        // Request/offered rules: a reader never asks for more than the writer offers.
        CHECK(writer.qos.m_reliability.kind >= reader.qos.m_reliability.kind);
        CHECK(writer.qos.m_durability.kind >= reader.qos.m_durability.kind);
        CHECK(writer.qos.m_deadline.period <= reader.qos.m_deadline.period);
        CHECK(writer.qos.m_ownership.kind == reader.qos.m_ownership.kind);
        CHECK(writer.qos.m_liveliness.lease_duration <= reader.qos.m_liveliness.lease_duration);
        // Fast DDS defaults to 10 instances; a fleet needs more.
        CHECK(writer.topic.resourceLimitsQos.max_instances >= 100);
        CHECK(reader.topic.resourceLimitsQos.max_instances >= 100);
        CHECK(reader.topic.resourceLimitsQos.max_samples >=
              reader.topic.resourceLimitsQos.max_instances * reader.topic.historyQos.depth);
    }
}

TEST_CASE("policy embeddings keep a durable history as long as the longest episode") {
    (void)participant_qos("loopback");
    eprosima::fastrtps::PublisherAttributes writer;
    REQUIRE(XMLProfileManager::fillPublisherAttributes("policy_embedding.writer", writer, false) == XMLP_ret::XML_OK);
    CHECK(writer.qos.m_durability.kind == eprosima::fastrtps::TRANSIENT_LOCAL_DURABILITY_QOS);
    CHECK(writer.qos.m_reliability.kind == eprosima::fastrtps::RELIABLE_RELIABILITY_QOS);
    CHECK(writer.topic.historyQos.depth >= 1000);
}
