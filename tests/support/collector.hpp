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

template <class T>
class Collector {
public:
    explicit Collector(dds::Participant& participant) {
        dds::ReaderOptions<T> options;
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
