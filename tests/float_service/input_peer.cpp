// A misbehaving robot for the FLOAT service tests: sends three good steps,
// then one kind of bad input, then waits until the service has it all.
//
//   float_input_peer <domain> <robot_id> <case> <dimension> <length>
//
// Cases: wrong_dimension, nan, backwards, repeat, gap, too_long,
// stale_segment, ended_episode, oversize (through plain Fast DDS, past the
// IDL bound), good (no bad input).

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <thread>

#include "armada/common/clock.hpp"
#include "armada/dds/participant.hpp"
#include "armada/dds/profiles.hpp"

namespace {

namespace msg = armada::msg;
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

msg::PolicyEmbedding step_sample(const std::string& robot, unsigned segment, unsigned step, std::size_t dimension,
                                 unsigned episode = 1) {
    msg::PolicyEmbedding s;
    s.robot_id(robot);
    msg::EpisodeRef ref;
    ref.task("pick");
    ref.policy_version("v1");
    ref.episode(episode);
    s.episode(ref);
    s.segment(segment);
    s.step(step);
    s.stamp_ns(armada::now_ns());
    std::vector<float> values(dimension);
    for (std::size_t i = 0; i < dimension; ++i) {
        values[i] = 1.0F + 0.1F * static_cast<float>((i * 7 + step) % 11);
    }
    s.embedding(std::move(values));
    return s;
}

int fail(const std::string& what) {
    std::fprintf(stderr, "float_input_peer: %s\n", what.c_str());
    return 1;
}

// Plain Fast DDS with the generated type: nothing stops an oversized sequence.
int send_oversize(int domain, const std::string& robot) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    auto choice = armada::dds::resolve_profile("loopback");
    if (!choice) {
        return fail(choice.error().message);
    }
    if (auto loaded = armada::dds::load_profiles(choice.value()); !loaded) {
        return fail(loaded.error().message);
    }
    fdds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile("armada_loopback", qos) != ReturnCode_t::RETCODE_OK) {
        return fail("no armada_loopback profile");
    }
    fdds::DomainParticipant* participant = factory->create_participant(domain, qos);
    if (participant == nullptr) {
        return fail("participant");
    }
    fdds::TypeSupport type(new msg::PolicyEmbeddingPubSubType());
    type.register_type(participant);
    auto* topic = participant->create_topic("armada/policy_embedding", type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* publisher = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    fdds::DataWriterQos writer_qos;
    if (topic == nullptr || publisher == nullptr ||
        publisher->get_datawriter_qos_from_profile("policy_embedding.writer", writer_qos) != ReturnCode_t::RETCODE_OK) {
        return fail("topic or publisher");
    }
    auto* writer = publisher->create_datawriter(topic, writer_qos);
    if (writer == nullptr) {
        return fail("writer");
    }
    fdds::PublicationMatchedStatus matched;
    for (int i = 0; i < 2000 && matched.current_count == 0; ++i) {
        writer->get_publication_matched_status(matched);
        std::this_thread::sleep_for(std::chrono::milliseconds(10));  // discovery, bounded
    }
    if (matched.current_count == 0) {
        return fail("no FLOAT service matched");
    }
    auto hostile = step_sample(robot, 0, 1, msg::EMBEDDING_DIM_MAX + 1);
    if (writer->write(&hostile, fdds::HANDLE_NIL) != ReturnCode_t::RETCODE_OK) {
        return fail("write");
    }
    writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(10, 0));
    participant->delete_contained_entities();
    factory->delete_participant(participant);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 6) {
        return fail("usage: float_input_peer <domain> <robot_id> <case> <dimension> <length>");
    }
    const int domain = std::atoi(argv[1]);
    const std::string robot = argv[2];
    const std::string kind = argv[3];
    const auto dimension = static_cast<std::size_t>(std::atoi(argv[4]));
    const auto length = static_cast<unsigned>(std::atoi(argv[5]));
    if (kind == "oversize") {
        return send_oversize(domain, robot);
    }
    auto participant = armada::dds::Participant::create({domain, "loopback", "float_input_peer"});
    if (!participant) {
        return fail(participant.error().message);
    }
    auto embeddings = participant.value()->create_writer<msg::PolicyEmbedding>();
    auto events = participant.value()->create_writer<msg::EpisodeEvent>();
    if (!embeddings || !events) {
        return fail("writers");
    }
    if (!embeddings->wait_for_matched(1, std::chrono::seconds(20)) ||
        !events->wait_for_matched(1, std::chrono::seconds(20))) {
        return fail("no FLOAT service matched");
    }
    const auto send = [&](const msg::PolicyEmbedding& s) { return embeddings->write(s).ok(); };
    bool ok = true;
    for (unsigned t = 1; t <= 3; ++t) {
        ok = ok && send(step_sample(robot, 0, t, dimension));
    }
    if (kind == "wrong_dimension") {
        ok = ok && send(step_sample(robot, 0, 4, dimension + 1));
    } else if (kind == "nan") {
        auto s = step_sample(robot, 0, 4, dimension);
        s.embedding()[0] = std::numeric_limits<float>::quiet_NaN();
        ok = ok && send(s);
    } else if (kind == "backwards") {
        ok = ok && send(step_sample(robot, 0, 2, dimension));
    } else if (kind == "repeat") {
        ok = ok && send(step_sample(robot, 0, 3, dimension));
    } else if (kind == "gap") {
        ok = ok && send(step_sample(robot, 0, 6, dimension));
    } else if (kind == "too_long") {
        ok = ok && send(step_sample(robot, 0, length + 1, dimension));
    } else if (kind == "stale_segment") {
        ok = ok && send(step_sample(robot, 1, 3, dimension));
        ok = ok && send(step_sample(robot, 0, 4, dimension));
    } else if (kind == "ended_episode") {
        // Episode 2 ends episode 1 (samples of one writer arrive in order).
        ok = ok && send(step_sample(robot, 0, 1, dimension, 2));
        ok = ok && send(step_sample(robot, 0, 4, dimension, 1));
    } else if (kind != "good") {
        return fail("unknown case " + kind);
    }
    (void)embeddings->wait_for_acknowledgments(std::chrono::seconds(10));
    (void)events->wait_for_acknowledgments(std::chrono::seconds(10));
    return ok ? 0 : fail("write failed");
}
