#pragma once

// A test's own DDS reader that keeps every valid sample it receives and lets
// the test wait, with a bound, until what it has satisfies a condition.

#include <catch2/catch.hpp>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <vector>

#include "armada/dds/participant.hpp"

namespace armada::test {

// A keep-all history, so that no sample is overwritten before the listener
// takes it (keep-last topics under a burst).
inline void every_sample(eprosima::fastdds::dds::DataReaderQos& qos) {
    qos.history().kind = eprosima::fastdds::dds::KEEP_ALL_HISTORY_QOS;
    qos.resource_limits().max_samples_per_instance = eprosima::fastdds::dds::LENGTH_UNLIMITED;
    qos.resource_limits().max_samples = eprosima::fastdds::dds::LENGTH_UNLIMITED;
}

template <class T>
class Collector {
public:
    // `adjust_qos` changes the topic's reader QoS (every_sample(), say).
    explicit Collector(dds::Participant& participant,
                       std::function<void(eprosima::fastdds::dds::DataReaderQos&)> adjust_qos = {}) {
        dds::ReaderOptions<T> options;
        options.adjust_qos = std::move(adjust_qos);
        options.on_sample = [this](const T& sample, const eprosima::fastdds::dds::SampleInfo& info) {
            if (!info.valid_data) {
                return;
            }
            {
                std::lock_guard lock(mutex_);
                samples_.push_back(sample);
            }
            changed_.notify_all();
        };
        auto reader = participant.create_reader<T>(std::move(options));
        REQUIRE(reader.ok());
        reader_.emplace(std::move(reader).value());
    }

    // True when `condition(samples)` held before the timeout.
    bool wait_until(const std::function<bool(const std::vector<T>&)>& condition, std::chrono::milliseconds timeout) {
        std::unique_lock lock(mutex_);
        return changed_.wait_for(lock, timeout, [&] { return condition(samples_); });
    }

    // Volatile topics reach only readers already matched: wait before the traffic starts.
    bool wait_for_matched(int writers, std::chrono::milliseconds timeout) const {
        return reader_->wait_for_matched(writers, timeout);
    }

    std::vector<T> samples() const {
        std::lock_guard lock(mutex_);
        return samples_;
    }

    void clear() {
        std::lock_guard lock(mutex_);
        samples_.clear();
    }

private:
    mutable std::mutex mutex_;
    std::condition_variable changed_;
    std::vector<T> samples_;
    std::optional<dds::Reader<T>> reader_;
};

}  // namespace armada::test
