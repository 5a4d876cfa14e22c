// Another vendor's DDS on every armada topic: the Cyclone DDS echo
// (cyclone_echo.cpp, a process of its own) reads what a Fast DDS participant
// writes and writes it back in the partition "echo", where a second Fast DDS
// participant reads it. A sample that comes back equal to what was sent was
// decoded by Cyclone and encoded again by Cyclone.

#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <condition_variable>
#include <map>
#include <mutex>

#include "armada/dds/example_samples.hpp"
#include "armada/dds/participant.hpp"
#include "armada/fleet/robot_queue_agent.hpp"
#include "domains.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;
namespace msg = armada::msg;
using armada::test::Process;

// Cyclone on the loopback interface only, finding Fast DDS by unicast.
const std::string cyclone_config =
    "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>"
    "</Discovery></Domain></CycloneDDS>";

// What came back on one topic.
template <class T>
struct Echoes {
    std::mutex mutex;
    std::condition_variable changed;
    std::vector<T> samples;
    int disposed = 0;
    int unregistered = 0;

    bool wait(const std::function<bool()>& done) {
        std::unique_lock lock(mutex);
        return changed.wait_for(lock, 20s, done);
    }
};

// Plain QoS on both sides: every armada writer's profile, made reliable and
// shared, matches the echo's reader; the echo reader takes what Cyclone offers.
// Transient local both ways: each side's discovery of the other completes on
// its own time, and a sample written before it did still arrives.
void plain_writer(fdds::DataWriterQos& qos) {
    qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    qos.ownership().kind = fdds::SHARED_OWNERSHIP_QOS;
}
void plain_reader(fdds::DataReaderQos& qos) {
    qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    qos.ownership().kind = fdds::SHARED_OWNERSHIP_QOS;
    qos.deadline() = fdds::DeadlineQosPolicy();
    qos.liveliness() = fdds::LivelinessQosPolicy();
    qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
}

// Reads the echoes in their partition; Cyclone relays every sample, whoever wrote it.
armada::Result<std::shared_ptr<armada::dds::Participant>> echo_receiver(int domain) {
    return armada::dds::Participant::create({.domain_id = domain,
                                             .profile = "loopback",
                                             .name = "interop receiver",
                                             .reads_from = {"echo"},
                                             .check_sources = false});
}

}  // namespace

TEST_CASE("a Cyclone DDS participant decodes and re-encodes every sample of every armada topic, both ways") {
    const int domain = armada::test::domain::cyclone_interop;
    Process echo(ARMADA_CYCLONE_ECHO, {std::to_string(domain)}, {"CYCLONEDDS_URI=" + cyclone_config});
    auto sender = armada::dds::Participant::create({domain, "loopback", "interop sender", nullptr});
    auto receiver = echo_receiver(domain);
    REQUIRE(sender.ok());
    REQUIRE(receiver.ok());

    armada::dds::for_each_topic_type([&]<class T>() {
        const std::string topic(armada::dds::TopicTraits<T>::name);
        INFO("topic " << topic);
        Echoes<T> echoes;
        armada::dds::ReaderOptions<T> reader_options;
        reader_options.adjust_qos = plain_reader;
        reader_options.on_sample = [&echoes](const T& sample, const fdds::SampleInfo& info) {
            {
                std::lock_guard lock(echoes.mutex);
                if (info.valid_data) {
                    echoes.samples.push_back(sample);
                } else if (info.instance_state == fdds::NOT_ALIVE_DISPOSED_INSTANCE_STATE) {
                    ++echoes.disposed;
                } else {
                    ++echoes.unregistered;
                }
            }
            echoes.changed.notify_all();
        };
        auto reader = receiver.value()->create_reader<T>(std::move(reader_options));
        armada::dds::WriterOptions writer_options;
        writer_options.adjust_qos = plain_writer;
        auto writer = sender.value()->create_writer<T>(writer_options);
        REQUIRE(reader.ok());
        REQUIRE(writer.ok());
        REQUIRE(writer->wait_for_matched(1, 30s));  // the echo's reader
        REQUIRE(reader->wait_for_matched(1, 30s));  // the echo's writer

        const T first = armada::dds::example_sample<T>(1);
        const T second = armada::dds::example_sample<T>(2);
        REQUIRE(writer->write(first).ok());
        REQUIRE(writer->write(second).ok());
        CHECK(echoes.wait([&] { return echoes.samples.size() >= 2; }));
        {
            std::lock_guard lock(echoes.mutex);
            REQUIRE(echoes.samples.size() == 2);
            CHECK(echoes.samples[0] == first);
            CHECK(echoes.samples[1] == second);
        }
    });

    echo.terminate();
    REQUIRE(echo.wait(10s) == 0);
    const auto summary = nlohmann::json::parse(echo.stdout_text());
    CHECK(summary["topics"].size() == armada::dds::topic_catalogue().size());
    for (const auto& [topic, counts] : summary["topics"].items()) {
        INFO(topic);
        CHECK(counts["valid"] == 2);
        CHECK(counts["disposed"] == 0);  // armada never disposes
        CHECK(counts["failed_writes"] == 0);
    }
    // Nothing armada sent failed to decode: no dispose or unregister with an MD5 key hash either.
    CHECK_THAT(echo.stderr_text(), !Catch::Contains("deserialization"));
}

TEST_CASE("the queue works across vendors: a request and its withdrawal reach a Cyclone DDS peer as data") {
    const int domain = armada::test::domain::cyclone_queue;
    Process echo(ARMADA_CYCLONE_ECHO, {std::to_string(domain)}, {"CYCLONEDDS_URI=" + cyclone_config});
    auto sender = armada::dds::Participant::create({domain, "loopback", "interop robot", nullptr});
    auto receiver = echo_receiver(domain);
    REQUIRE(sender.ok());
    REQUIRE(receiver.ok());
    Echoes<msg::InterventionRequest> echoes;
    armada::dds::ReaderOptions<msg::InterventionRequest> options;
    options.adjust_qos = plain_reader;
    options.on_sample = [&echoes](const msg::InterventionRequest& r, const fdds::SampleInfo& info) {
        {
            std::lock_guard lock(echoes.mutex);
            if (info.valid_data) echoes.samples.push_back(r);
        }
        echoes.changed.notify_all();
    };
    auto reader = receiver.value()->create_reader<msg::InterventionRequest>(std::move(options));
    REQUIRE(reader.ok());
    REQUIRE(reader->wait_for_matched(1, 30s));

    // The robot's own queue link: what it writes when it asks for help and when it is served.
    auto link = armada::fleet::RobotQueueLink::start(sender.value(), {"r1", nullptr, nullptr});
    REQUIRE(link.ok());
    msg::InterventionRequest request = armada::dds::example_sample<msg::InterventionRequest>(2);
    request.robot_id("r1");
    armada::fleet::QueueOutputs asked;
    asked.requests.push_back(request);
    REQUIRE(link.value()->write(asked).ok());
    // Keep-last 1: the withdrawal would replace a request the peer's reader had not matched yet.
    REQUIRE(echoes.wait([&] { return !echoes.samples.empty(); }));
    armada::fleet::QueueOutputs served;
    served.withdrawals.push_back(request);
    REQUIRE(link.value()->write(served).ok());
    REQUIRE(echoes.wait([&] { return echoes.samples.size() >= 2; }));
    {
        std::lock_guard lock(echoes.mutex);
        CHECK(echoes.samples[0] == request);
        CHECK_FALSE(echoes.samples[0].withdrawn());
        CHECK(echoes.samples[1].withdrawn());
        CHECK(echoes.samples[1].request_id() == request.request_id());
    }
    link.value().reset();
    echo.terminate();
    REQUIRE(echo.wait(10s) == 0);
    CHECK_THAT(echo.stderr_text(), !Catch::Contains("deserialization"));
}
