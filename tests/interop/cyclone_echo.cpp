// A participant on Eclipse Cyclone DDS (its C API, types from idl/ by
// Cyclone's idlc): it reads every armada topic in the default partition and
// writes each sample back, as Cyclone decoded it, in the partition "echo";
// a dispose or an unregister it receives it repeats there. At SIGTERM it
// prints what it received per topic as JSON. Fast DDS is nowhere in this
// process: what armada's processes read back, Cyclone encoded.

#include <dds/dds.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include "control.h"
#include "detection.h"
#include "driver.h"
#include "episode.h"
#include "fleet.h"
#include "health.h"
#include "perception.h"
#include "sim.h"

namespace {

struct Topic {
    const char* name;
    const dds_topic_descriptor_t* descriptor;
    dds_entity_t reader = 0;
    dds_entity_t writer = 0;
    unsigned valid = 0, disposed = 0, unregistered = 0, failed_writes = 0;
};

std::atomic<bool> stopping{false};

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: cyclone_echo DOMAIN_ID\n");
        return 2;
    }
    const dds_domainid_t domain = static_cast<dds_domainid_t>(std::stoi(argv[1]));
    std::signal(SIGTERM, [](int) { stopping = true; });
    std::signal(SIGINT, [](int) { stopping = true; });

    std::vector<Topic> topics{
        {"armada/observation", &armada_msg_Observation_desc},
        {"armada/policy_embedding", &armada_msg_PolicyEmbedding_desc},
        {"armada/rewind_reference", &armada_msg_RewindReference_desc},
        {"armada/float_index", &armada_msg_FloatIndex_desc},
        {"armada/failure_alert", &armada_msg_FailureAlert_desc},
        {"armada/threshold_state", &armada_msg_ThresholdState_desc},
        {"armada/detector_status", &armada_msg_DetectorStatus_desc},
        {"armada/intervention_request", &armada_msg_InterventionRequest_desc},
        {"armada/operator_status", &armada_msg_OperatorStatus_desc},
        {"armada/assignment", &armada_msg_Assignment_desc},
        {"armada/assignment_ack", &armada_msg_AssignmentAck_desc},
        {"armada/dispatch_status", &armada_msg_DispatchStatus_desc},
        {"armada/teleop_command", &armada_msg_TeleopCommand_desc},
        {"armada/robot_state", &armada_msg_RobotState_desc},
        {"armada/episode_event", &armada_msg_EpisodeEvent_desc},
        {"armada/service_status", &armada_msg_ServiceStatus_desc},
        {"armada/sim_state", &armada_msg_SimState_desc},
        {"armada/policy_action", &armada_msg_PolicyAction_desc},
        {"armada/arm_state", &armada_msg_ArmState_desc},
        {"armada/camera_frames", &armada_msg_CameraFrames_desc},
        {"armada/arm_command", &armada_msg_ArmCommand_desc},
    };

    const dds_entity_t participant = dds_create_participant(domain, nullptr, nullptr);
    if (participant < 0) {
        std::fprintf(stderr, "cyclone_echo: dds_create_participant: %s\n", dds_strretcode(participant));
        return 1;
    }
    dds_qos_t* echo_partition = dds_create_qos();
    dds_qset_partition1(echo_partition, "echo");
    const dds_entity_t subscriber = dds_create_subscriber(participant, nullptr, nullptr);
    const dds_entity_t publisher = dds_create_publisher(participant, echo_partition, nullptr);
    // Reliable, keep all, transient local, as the test's Fast DDS writer and
    // reader: a sample written before discovery completed on both sides arrives.
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    const dds_entity_t waitset = dds_create_waitset(participant);
    for (auto& t : topics) {
        const dds_entity_t topic = dds_create_topic(participant, t.descriptor, t.name, nullptr, nullptr);
        t.reader = dds_create_reader(subscriber, topic, qos, nullptr);
        t.writer = dds_create_writer(publisher, topic, qos, nullptr);
        if (topic < 0 || t.reader < 0 || t.writer < 0) {
            std::fprintf(stderr, "cyclone_echo: cannot create the entities of %s\n", t.name);
            return 1;
        }
        dds_waitset_attach(waitset, dds_create_readcondition(t.reader, DDS_ANY_STATE), t.reader);
    }
    std::fprintf(stderr, "cyclone_echo: up on domain %d, %zu topics\n", static_cast<int>(domain), topics.size());

    constexpr int batch = 16;
    while (!stopping) {
        dds_attach_t triggered[32];
        const dds_return_t n = dds_waitset_wait(waitset, triggered, 32, DDS_MSECS(100));
        if (n <= 0) continue;
        for (auto& t : topics) {
            void* samples[batch] = {};
            dds_sample_info_t infos[batch];
            const dds_return_t taken = dds_take(t.reader, samples, infos, batch, batch);
            for (dds_return_t i = 0; i < taken; ++i) {
                dds_return_t written = DDS_RETCODE_OK;
                if (infos[i].valid_data) {
                    ++t.valid;
                    written = dds_write(t.writer, samples[i]);
                } else if (infos[i].instance_state == DDS_IST_NOT_ALIVE_DISPOSED) {
                    ++t.disposed;
                    written = dds_dispose(t.writer, samples[i]);  // an invalid sample carries the key
                } else {
                    ++t.unregistered;
                    written = dds_unregister_instance(t.writer, samples[i]);
                }
                if (written != DDS_RETCODE_OK) ++t.failed_writes;
            }
            if (taken > 0) dds_return_loan(t.reader, samples, taken);
        }
    }

    std::printf("{\"topics\": {");
    for (std::size_t i = 0; i < topics.size(); ++i) {
        const auto& t = topics[i];
        std::printf("%s\"%s\": {\"valid\": %u, \"disposed\": %u, \"unregistered\": %u, \"failed_writes\": %u}",
                    i == 0 ? "" : ", ", t.name, t.valid, t.disposed, t.unregistered, t.failed_writes);
    }
    std::printf("}}\n");
    dds_delete_qos(qos);
    dds_delete_qos(echo_partition);
    dds_delete(participant);
    return 0;
}
