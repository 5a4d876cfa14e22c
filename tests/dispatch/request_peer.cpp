// A robot that sends bad requests, for the dispatcher tests: one good request
// written twice (a duplicate), replayed after it was served (stale), then
// malformed ones, one from an unknown robot and one for an unknown task.
//
//   request_peer <domain>      prints {"activations": N} and exits 0

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <limits>
#include <mutex>

#include "armada/common/clock.hpp"
#include "armada/common/logging.hpp"
#include "armada/dds/participant.hpp"
#include "armada/fleet/robot_queue_agent.hpp"

namespace msg = armada::msg;

int main(int argc, char** argv) {
    armada::logging::init({"request_peer", "", spdlog::level::info});  // logs to stderr, JSON to stdout
    if (argc != 2) {
        std::fprintf(stderr, "usage: request_peer <domain>\n");
        return 2;
    }
    auto participant = armada::dds::Participant::create({std::atoi(argv[1]), "loopback", "request_peer"});
    if (!participant) {
        std::fprintf(stderr, "%s\n", participant.error().message.c_str());
        return 1;
    }
    std::mutex mutex;
    std::condition_variable changed;
    int activations = 0;
    bool released = false;
    armada::fleet::RobotQueueAgentOptions options;
    options.robot_id = "dup";
    options.on_active = [&](const msg::Assignment&) {
        std::lock_guard lock(mutex);
        ++activations;
    };
    options.on_released = [&](const msg::Assignment&) {
        {
            std::lock_guard lock(mutex);
            released = true;
        }
        changed.notify_all();
    };
    auto agent = armada::fleet::RobotQueueAgent::start(participant.value(), options);
    auto raw = participant.value()->create_writer<msg::InterventionRequest>();
    armada::dds::ReaderOptions<msg::InterventionRequest> copy_options;
    std::optional<msg::InterventionRequest> sent;
    copy_options.on_sample = [&](const msg::InterventionRequest& r, const eprosima::fastdds::dds::SampleInfo& info) {
        if (info.valid_data && r.robot_id() == "dup") {
            std::lock_guard lock(mutex);
            sent = r;
            changed.notify_all();
        }
    };
    auto copy = participant.value()->create_reader<msg::InterventionRequest>(std::move(copy_options));
    if (!agent || !raw || !copy || !raw->wait_for_matched(2, std::chrono::seconds(20))) {
        std::fprintf(stderr, "request_peer: setup failed or no dispatcher\n");
        return 1;
    }
    armada::fleet::RequestSpec spec;
    spec.episode.task("pick_place");
    spec.episode.policy_version("v1");
    spec.episode.episode(1);
    spec.index = 1.2;
    spec.threshold = 1.0;
    if (!agent.value()->request(spec)) {
        return 1;
    }
    std::unique_lock lock(mutex);
    if (!changed.wait_for(lock, std::chrono::seconds(20), [&] { return sent.has_value(); })) {
        std::fprintf(stderr, "request_peer: own request never seen\n");
        return 1;
    }
    const msg::InterventionRequest original = *sent;
    lock.unlock();
    (void)raw->write(original);  // duplicate
    lock.lock();
    if (!changed.wait_for(lock, std::chrono::seconds(60), [&] { return released; })) {
        std::fprintf(stderr, "request_peer: never served\n");
        return 1;
    }
    lock.unlock();
    (void)raw->write(original);  // stale: served already

    const auto bad = [&](auto change) {
        msg::InterventionRequest r = original;
        r.robot_id("bad");
        r.request_id(fmt::format("bad-{}", armada::now_ns()));
        change(r);
        (void)raw->write(r);
    };
    bad([](msg::InterventionRequest& r) { r.request_id(""); });
    bad([](msg::InterventionRequest& r) { r.index(std::numeric_limits<double>::quiet_NaN()); });
    bad([](msg::InterventionRequest& r) { r.episode().task(""); });
    bad([](msg::InterventionRequest& r) { r.enqueued_ns(0); });
    bad([](msg::InterventionRequest& r) { r.robot_id("intruder"); });
    bad([](msg::InterventionRequest& r) { r.episode().task("juggling"); });
    (void)raw->wait_for_acknowledgments(std::chrono::seconds(10));
    lock.lock();
    std::cout << nlohmann::json{{"activations", activations}}.dump() << std::endl;
    return 0;
}
