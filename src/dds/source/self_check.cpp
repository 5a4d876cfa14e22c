#include "armada/dds/self_check.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <mutex>

#include "armada/common/clock.hpp"
#include "armada/common/shutdown.hpp"
#include "armada/dds/example_samples.hpp"
#include "armada/dds/locators.hpp"

namespace armada::dds {

namespace {

using Clock = std::chrono::steady_clock;

struct TopicProbe {
    std::mutex mutex;
    TopicCheck check;
};

}  // namespace

bool SelfCheckReport::all_received() const {
    return !topics.empty() &&
           std::all_of(topics.begin(), topics.end(), [](const TopicCheck& t) { return t.received && t.intact; });
}

Result<void> run_self_check_publisher(const ParticipantOptions& options, std::chrono::milliseconds duration,
                                      std::chrono::milliseconds period) {
    auto participant = Participant::create(options);
    if (!participant) {
        return participant.error();
    }
    std::vector<std::function<Result<void>()>> publishers;
    Result<void> failure = success();
    for_each_topic_type([&]<class T>() {
        if (!failure) {
            return;
        }
        auto writer = participant.value()->template create_writer<T>();
        if (!writer) {
            failure = writer.error();
            return;
        }
        auto shared = std::make_shared<Writer<T>>(std::move(writer).value());
        publishers.emplace_back([shared] { return shared->write(example_sample<T>(self_check_seed)); });
    });
    if (!failure) {
        return failure;
    }
    const auto end = Clock::now() + duration;
    while (Clock::now() < end) {
        for (auto& publish : publishers) {
            if (auto written = publish(); !written) {
                spdlog::warn("{}", written.error().message);
            }
        }
        if (Shutdown::wait_for(period)) {
            break;
        }
    }
    return success();
}

Result<SelfCheckReport> run_self_check_subscriber(const ParticipantOptions& options,
                                                  std::chrono::milliseconds timeout) {
    LocatorObserver peers;
    ParticipantOptions with_listener = options;
    with_listener.listener = &peers;
    auto participant = Participant::create(with_listener);
    if (!participant) {
        return participant.error();
    }

    std::vector<std::shared_ptr<TopicProbe>> probes;
    std::vector<std::shared_ptr<void>> readers;  // keeps every reader alive until the end
    std::atomic<int> pending{0};
    std::mutex done_mutex;
    std::condition_variable done;
    Result<void> failure = success();

    for_each_topic_type([&]<class T>() {
        if (!failure) {
            return;
        }
        auto probe = std::make_shared<TopicProbe>();
        probe->check.topic = std::string(TopicTraits<T>::name);
        probes.push_back(probe);
        ++pending;
        ReaderOptions<T> reader_options;
        reader_options.on_sample = [probe, &pending, &done, &done_mutex](const T& sample,
                                                                         const fdds::SampleInfo& info) {
            if (!info.valid_data) {
                return;
            }
            std::lock_guard lock(probe->mutex);
            if (probe->check.intact) {
                return;
            }
            const bool first = !probe->check.received;
            probe->check.received = true;
            probe->check.intact = sample == example_sample<T>(self_check_seed);
            if (first) {
                const auto sent_ns = info.source_timestamp.to_ns();
                probe->check.age_ms = static_cast<double>(now_ns() - sent_ns) / 1e6;
            }
            if (probe->check.intact) {
                {
                    std::lock_guard done_lock(done_mutex);
                    --pending;
                }
                done.notify_all();
            }
        };
        auto reader = participant.value()->template create_reader<T>(std::move(reader_options));
        if (!reader) {
            failure = reader.error();
            return;
        }
        readers.push_back(std::make_shared<Reader<T>>(std::move(reader).value()));
    });
    if (!failure) {
        return failure.error();
    }

    {
        std::unique_lock lock(done_mutex);
        done.wait_for(lock, timeout, [&] { return pending.load() == 0 || Shutdown::requested(); });
    }
    readers.clear();  // no callback may touch the probes after this point

    SelfCheckReport report;
    for (const auto& probe : probes) {
        std::lock_guard lock(probe->mutex);
        report.topics.push_back(probe->check);
    }
    for (auto& entity : peers.entities()) {
        if (entity.name.rfind("participant ", 0) == 0) {
            report.peers.push_back(
                {entity.name.substr(12), std::move(entity.report.locators), std::move(entity.report.violations)});
        }
    }
    return report;
}

}  // namespace armada::dds
