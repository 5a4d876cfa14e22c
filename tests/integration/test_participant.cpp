// Participants, writers and readers made through src/dds talk to each other
// with the QoS of qos.xml, and creation errors name the entity.

#include <catch2/catch.hpp>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <condition_variable>
#include <mutex>

#include "armada/dds/example_samples.hpp"
#include "armada/dds/participant.hpp"
#include "domains.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace msg = armada::msg;
using namespace std::chrono_literals;

}  // namespace

TEST_CASE("a keyed reliable topic delivers samples and disposals") {
    const int domain = armada::test::domain::participant_entities;
    auto publisher = armada::dds::Participant::create({domain, "loopback", "queue_writer"});
    auto subscriber = armada::dds::Participant::create({domain, "loopback", "queue_reader"});
    REQUIRE(publisher.ok());
    REQUIRE(subscriber.ok());
    auto writer = publisher.value()->create_writer<msg::InterventionRequest>();
    auto reader = subscriber.value()->create_reader<msg::InterventionRequest>();
    REQUIRE(writer.ok());
    REQUIRE(reader.ok());
    REQUIRE(writer->wait_for_matched(1, 20s));

    const auto request = armada::dds::example_sample<msg::InterventionRequest>(5);
    REQUIRE(writer->write(request).ok());
    REQUIRE(reader->wait_for_data(10s));
    auto taken = reader->take();
    REQUIRE(taken.size() == 1);
    CHECK(taken[0].info.valid_data);
    CHECK(taken[0].data == request);

    REQUIRE(writer->dispose(request).ok());
    REQUIRE(reader->wait_for_data(10s));
    auto disposed = reader->take();
    REQUIRE(disposed.size() == 1);
    CHECK_FALSE(disposed[0].info.valid_data);
    CHECK(disposed[0].info.instance_state == fdds::NOT_ALIVE_DISPOSED_INSTANCE_STATE);
}

TEST_CASE("a late reader of a transient-local topic receives the last sample per robot") {
    const int domain = armada::test::domain::late_reader;
    auto publisher = armada::dds::Participant::create({domain, "loopback", "alerts"});
    REQUIRE(publisher.ok());
    auto writer = publisher.value()->create_writer<msg::FailureAlert>();
    REQUIRE(writer.ok());
    for (std::uint32_t robot = 0; robot < 12; ++robot) {  // more than Fast DDS's default 10 instances
        REQUIRE(writer->write(armada::dds::example_sample<msg::FailureAlert>(robot)).ok());
    }
    auto subscriber = armada::dds::Participant::create({domain, "loopback", "late_reader"});
    REQUIRE(subscriber.ok());
    auto reader = subscriber.value()->create_reader<msg::FailureAlert>();
    REQUIRE(reader.ok());
    std::vector<armada::dds::Reader<msg::FailureAlert>::Received> all;
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (all.size() < 12 && std::chrono::steady_clock::now() < deadline) {
        if (reader->wait_for_data(1s)) {
            auto taken = reader->take();
            all.insert(all.end(), taken.begin(), taken.end());
        }
    }
    CHECK(all.size() == 12);
}

TEST_CASE("a reader callback sees every sample without blocking take()") {
    const int domain = armada::test::domain::reader_callback;
    auto participant = armada::dds::Participant::create({domain, "loopback", "embeddings"});
    REQUIRE(participant.ok());
    std::mutex mutex;
    std::condition_variable changed;
    std::vector<std::uint32_t> steps;
    armada::dds::ReaderOptions<msg::PolicyEmbedding> options;
    options.on_sample = [&](const msg::PolicyEmbedding& sample, const fdds::SampleInfo& info) {
        if (!info.valid_data) {
            return;
        }
        {
            std::lock_guard lock(mutex);
            steps.push_back(sample.step());
        }
        changed.notify_all();
    };
    auto reader = participant.value()->create_reader<msg::PolicyEmbedding>(std::move(options));
    auto writer = participant.value()->create_writer<msg::PolicyEmbedding>();
    REQUIRE(reader.ok());
    REQUIRE(writer.ok());
    REQUIRE(writer->wait_for_matched(1, 20s));
    auto sample = armada::dds::example_sample<msg::PolicyEmbedding>(1);
    for (std::uint32_t step = 1; step <= 200; ++step) {
        sample.step(step);
        REQUIRE(writer->write(sample).ok());
    }
    std::unique_lock lock(mutex);
    REQUIRE(changed.wait_for(lock, 20s, [&] { return steps.size() == 200; }));
    for (std::uint32_t i = 0; i < 200; ++i) {
        CHECK(steps[i] == i + 1);
    }
}

TEST_CASE("a writer profile that does not exist is named in the error") {
    auto participant = armada::dds::Participant::create({armada::test::domain::bad_profile, "loopback", "bad_profile"});
    REQUIRE(participant.ok());
    armada::dds::WriterOptions options;
    options.profile = "no_such.writer";
    auto writer = participant.value()->create_writer<msg::RobotState>(options);
    REQUIRE_FALSE(writer.ok());
    CHECK(writer.error().message ==
          "no data_writer profile 'no_such.writer' for topic armada/robot_state (config/qos.xml)");
}

TEST_CASE("inconsistent QoS is refused with the topic and profile named") {
    auto participant =
        armada::dds::Participant::create({armada::test::domain::inconsistent_qos, "loopback", "inconsistent"});
    REQUIRE(participant.ok());
    armada::dds::WriterOptions options;
    options.adjust_qos = [](fdds::DataWriterQos& qos) {
        // A liveliness announcement slower than its lease can never keep the writer alive.
        qos.liveliness().lease_duration = eprosima::fastrtps::Duration_t(1, 0);
        qos.liveliness().announcement_period = eprosima::fastrtps::Duration_t(2, 0);
    };
    auto writer = participant.value()->create_writer<msg::RobotState>(options);
    REQUIRE_FALSE(writer.ok());
    CHECK_THAT(writer.error().message, Catch::StartsWith("cannot create the writer of topic armada/robot_state with "
                                                         "profile 'robot_state.writer'"));
}

TEST_CASE("an unknown profile name fails participant creation with a clear error") {
    auto participant = armada::dds::Participant::create({1, "wifi", "nobody"});
    REQUIRE_FALSE(participant.ok());
    CHECK_THAT(participant.error().message, Catch::StartsWith("unknown DDS profile 'wifi'"));
}

TEST_CASE("a reader refuses a hostile sample from another participant and keeps receiving") {
    const int domain = armada::test::domain::hostile_samples;
    auto subscriber = armada::dds::Participant::create({domain, "loopback", "victim"});
    REQUIRE(subscriber.ok());
    std::mutex mutex;
    std::condition_variable changed;
    std::vector<std::uint32_t> steps;
    armada::dds::ReaderOptions<msg::PolicyEmbedding> options;
    options.on_sample = [&](const msg::PolicyEmbedding& sample, const fdds::SampleInfo& info) {
        if (info.valid_data) {
            std::lock_guard lock(mutex);
            steps.push_back(sample.step());
        }
        changed.notify_all();
    };
    auto reader = subscriber.value()->create_reader<msg::PolicyEmbedding>(std::move(options));
    REQUIRE(reader.ok());

    // The attacker uses plain Fast DDS and the generated type without our checks,
    // which lets it send an embedding one float over EMBEDDING_DIM_MAX.
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipantQos qos;
    REQUIRE(factory->get_participant_qos_from_profile("armada_loopback", qos) ==
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    fdds::DomainParticipant* attacker = factory->create_participant(domain, qos);
    REQUIRE(attacker != nullptr);
    fdds::TypeSupport type(new msg::PolicyEmbeddingPubSubType());
    REQUIRE(type.register_type(attacker) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    auto* topic = attacker->create_topic("armada/policy_embedding", type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* publisher = attacker->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    REQUIRE(topic != nullptr);
    REQUIRE(publisher != nullptr);
    fdds::DataWriterQos writer_qos;
    REQUIRE(publisher->get_datawriter_qos_from_profile("policy_embedding.writer", writer_qos) ==
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    auto* writer = publisher->create_datawriter(topic, writer_qos);
    REQUIRE(writer != nullptr);
    REQUIRE(reader->wait_for_matched(1, 20s));

    auto hostile = armada::dds::example_sample<msg::PolicyEmbedding>(1);
    hostile.step(666);
    hostile.embedding(std::vector<float>(msg::EMBEDDING_DIM_MAX + 1, 1.0F));
    REQUIRE(writer->write(&hostile, fdds::HANDLE_NIL) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    auto valid = armada::dds::example_sample<msg::PolicyEmbedding>(1);
    valid.step(7);
    REQUIRE(writer->write(&valid, fdds::HANDLE_NIL) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);

    {
        std::unique_lock lock(mutex);
        REQUIRE(changed.wait_for(lock, 20s, [&] { return !steps.empty(); }));
        CHECK(steps == std::vector<std::uint32_t>{7});
    }
    attacker->delete_contained_entities();
    factory->delete_participant(attacker);
}
