// Participants, writers and readers made through src/dds talk to each other
// with the QoS of qos.xml, and creation errors name the entity; readers refuse
// samples from a writer outside the sender's partition, and a second process
// with an exclusive identity finds out.

#include <catch2/catch.hpp>

#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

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

TEST_CASE("a reader refuses samples whose ids claim another sender than their writer's partition") {
    const int domain = armada::test::domain::forged_sources;
    const auto as = [domain](const std::string& partition) {
        auto participant = armada::dds::Participant::create(
            {.domain_id = domain, .profile = "loopback", .name = "writes in " + partition, .writes_in = partition});
        REQUIRE(participant.ok());
        return participant.value();
    };
    auto r1 = as(armada::dds::robot_partition("r1"));
    auto r2 = as(armada::dds::robot_partition("r2"));
    auto bridge = as("");  // a tool in the default partition: accepted, it cannot exist under DDS Security
    auto dispatcher = as("dispatch");

    std::mutex mutex;
    std::condition_variable changed;
    std::vector<std::string> alive;  // "<robot>:<request>" of valid samples, "ended" of the others
    armada::dds::ReaderOptions<msg::InterventionRequest> options;
    options.on_sample = [&](const msg::InterventionRequest& r, const fdds::SampleInfo& info) {
        std::lock_guard lock(mutex);
        // An ended instance carries no data: its handle says which it is.
        alive.push_back(info.valid_data ? r.robot_id().to_string() + ":" + r.request_id().to_string() : "ended");
        changed.notify_all();
    };
    auto reader = dispatcher->create_reader<msg::InterventionRequest>(std::move(options));
    REQUIRE(reader.ok());
    auto from_r1 = r1->create_writer<msg::InterventionRequest>();
    auto from_r2 = r2->create_writer<msg::InterventionRequest>();
    auto from_bridge = bridge->create_writer<msg::InterventionRequest>();
    REQUIRE(from_r1.ok());
    REQUIRE(from_r2.ok());
    REQUIRE(from_bridge.ok());
    REQUIRE(reader->wait_for_matched(3, 20s));
    const auto request = [](const std::string& robot, const std::string& id) {
        msg::InterventionRequest r;
        r.robot_id(robot);
        r.request_id(id);
        return r;
    };
    REQUIRE(from_r2->write(request("r1", "forged")).ok());  // r2 in r1's name
    REQUIRE(from_r2->dispose(request("r1", "")).ok());      // and ending r1's request
    REQUIRE(from_r1->write(request("r1", "real")).ok());
    REQUIRE(from_r2->write(request("r2", "own")).ok());
    REQUIRE(from_bridge->write(request("r3", "bridged")).ok());
    {
        std::unique_lock lock(mutex);
        REQUIRE(changed.wait_for(lock, 10s, [&] { return alive.size() >= 3; }));
    }
    // r1's instance is known now: r2's dispose is refused (Fast DDS still marks the instance
    // disposed, so r1 writes again before it ends the instance itself).
    REQUIRE(from_r2->dispose(request("r1", "")).ok());
    REQUIRE(from_r1->write(request("r1", "again")).ok());
    REQUIRE(from_r1->dispose(request("r1", "")).ok());
    {
        std::unique_lock lock(mutex);
        REQUIRE(changed.wait_for(lock, 10s, [&] { return alive.size() >= 5; }));
        CHECK(alive == std::vector<std::string>{"r1:real", "r2:own", "r3:bridged", "r1:again", "ended"});
    }
    CHECK(reader->counters().forged == 2);  // the forged request and the second dispose (the first had nothing to end)
    // r2 moves its writer into r1's partition once discovered: nothing of it is taken any more.
    auto* publisher = const_cast<fdds::Publisher*>(from_r2->native()->get_publisher());  // as an attacker would
    fdds::PublisherQos moved = publisher->get_qos();
    moved.partition().clear();
    moved.partition().push_back("robot/r1");
    REQUIRE(publisher->set_qos(moved) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    REQUIRE(reader->wait_for_matched(3, 20s));
    const auto forged_before = reader->counters().forged;
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (reader->counters().forged == forged_before && std::chrono::steady_clock::now() < deadline) {
        REQUIRE(from_r2->write(request("r1", "moved")).ok());
        std::this_thread::sleep_for(20ms);
    }
    CHECK(reader->counters().forged > forged_before);
    REQUIRE(from_r1->write(request("r1", "last")).ok());
    {
        std::unique_lock lock(mutex);
        REQUIRE(changed.wait_for(lock, 10s, [&] { return alive.size() >= 6; }));
        CHECK(alive.back() == "r1:last");
        CHECK(std::find(alive.begin(), alive.end(), "r1:moved") == alive.end());
    }
}

TEST_CASE("a reader with its own partitions follows them when they change, and no participant warns of it") {
    const int domain = armada::test::domain::reader_partitions;
    // What Fast DDS logs (through armada's bridge into spdlog) while the partitions move.
    auto warnings = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(256);
    warnings->set_level(spdlog::level::warn);
    spdlog::default_logger()->sinks().push_back(warnings);
    auto op1 = armada::dds::Participant::create({.domain_id = domain,
                                                 .profile = "loopback",
                                                 .name = "op1",
                                                 .writes_in = armada::dds::operator_partition("op1")});
    auto robot = armada::dds::Participant::create({.domain_id = domain, .profile = "loopback", .name = "robot"});
    REQUIRE(op1.ok());
    REQUIRE(robot.ok());
    std::atomic<int> received{0};
    armada::dds::ReaderOptions<msg::TeleopCommand> options;
    options.partitions = {"operator/"};
    options.on_sample = [&](const msg::TeleopCommand&, const fdds::SampleInfo& info) {
        if (info.valid_data) ++received;
    };
    auto reader = robot.value()->create_reader<msg::TeleopCommand>(std::move(options));
    auto writer = op1.value()->create_writer<msg::TeleopCommand>();
    REQUIRE(reader.ok());
    REQUIRE(writer.ok());
    // Discovery announces readers in the order they were made: once op1 has matched a reader made after the
    // teleop reader, it knows the teleop reader too, so the partition change below reaches it as an update.
    armada::dds::ReaderOptions<msg::RobotState> probe_options;
    probe_options.partitions = {armada::dds::operator_partition("op1")};
    auto probe_reader = robot.value()->create_reader<msg::RobotState>(std::move(probe_options));
    auto probe_writer = op1.value()->create_writer<msg::RobotState>();
    REQUIRE(probe_reader.ok());
    REQUIRE(probe_writer.ok());
    REQUIRE(probe_writer->wait_for_matched(1, 20s));
    msg::TeleopCommand command;
    command.robot_id("r1");
    command.operator_id("op1");
    // Matched only while the reader reads op1's partition, again after it left it.
    for (int round = 0; round < 2; ++round) {
        REQUIRE(reader->set_partitions({armada::dds::operator_partition("op1")}).ok());
        REQUIRE(writer->wait_for_matched(1, 20s));
        const int before = received;
        const auto deadline = std::chrono::steady_clock::now() + 10s;
        while (received == before && std::chrono::steady_clock::now() < deadline) {
            REQUIRE(writer->write(command).ok());
            std::this_thread::sleep_for(10ms);
        }
        CHECK(received > before);
        REQUIRE(reader->set_partitions({"operator/"}).ok());
        const bool unmatched = [&] {
            const auto until = std::chrono::steady_clock::now() + 10s;
            while (std::chrono::steady_clock::now() < until) {
                if (writer->counters().matched == 0) return true;
                std::this_thread::sleep_for(10ms);
            }
            return false;
        }();
        CHECK(unmatched);
    }
    eprosima::fastdds::dds::Log::Flush();
    spdlog::default_logger()->sinks().pop_back();
    // A partition change is no incompatible QoS update for the other participants (it was, with data sharing
    // left automatic: the first change announced another data-sharing setting).
    for (const auto& line : warnings->last_formatted()) {
        INFO(line);
        CHECK(line.find("incompatible") == std::string::npos);
        CHECK(line.find("Data sharing") == std::string::npos);
    }
}

TEST_CASE("the second participant with one exclusive identity learns it is the duplicate, the first that it has one") {
    const int domain = armada::test::domain::exclusive_identity;
    const auto console = [domain](const std::string& name) {
        auto participant = armada::dds::Participant::create({.domain_id = domain,
                                                             .profile = "loopback",
                                                             .name = name,
                                                             .writes_in = armada::dds::operator_partition("op1"),
                                                             .exclusive = true});
        REQUIRE(participant.ok());
        return participant.value();
    };
    auto first = console("first console");
    auto other_operator = armada::dds::Participant::create({.domain_id = domain,
                                                            .profile = "loopback",
                                                            .name = "op2",
                                                            .writes_in = armada::dds::operator_partition("op2"),
                                                            .exclusive = true});
    REQUIRE(other_operator.ok());
    auto second = console("second console");
    const auto wait_conflict = [](const armada::dds::Participant& p) {
        const auto until = std::chrono::steady_clock::now() + 20s;
        while (!p.identity_conflict() && std::chrono::steady_clock::now() < until) {
            std::this_thread::sleep_for(10ms);
        }
        return p.identity_conflict();
    };
    const auto seen_by_second = wait_conflict(*second);
    const auto seen_by_first = wait_conflict(*first);
    REQUIRE(seen_by_second.has_value());
    REQUIRE(seen_by_first.has_value());
    CHECK(seen_by_second->other_name == "first console");
    CHECK(seen_by_second->other_is_older);
    CHECK(seen_by_first->other_name == "second console");
    CHECK_FALSE(seen_by_first->other_is_older);
    CHECK_FALSE(other_operator.value()->identity_conflict().has_value());
}
