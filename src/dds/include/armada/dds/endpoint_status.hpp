#pragma once

// What a reader or writer has seen of its peers, updated from Fast DDS
// listener threads and waited on by services and tests (never fixed sleeps).

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace armada::dds {

struct EndpointCounters {
    int matched = 0;                      // currently matched remote endpoints
    std::uint64_t deadline_missed = 0;    // offered (writer) or requested (reader)
    std::uint64_t liveliness_events = 0;  // lost (writer) or changed (reader)
    int alive_writers = 0;                // reader: writers whose liveliness holds
    std::uint64_t samples_lost = 0;       // reader
    std::uint64_t samples_rejected = 0;   // reader: resource limits
    std::uint64_t data_events = 0;        // reader: data-available notifications
    std::uint64_t forged = 0;             // reader: samples refused for claiming another sender (sources.hpp)
};

class EndpointStatus {
public:
    EndpointCounters snapshot() const {
        std::lock_guard lock(mutex_);
        return counters_;
    }

    template <class Update>
    void update(Update&& change) {
        {
            std::lock_guard lock(mutex_);
            change(counters_);
        }
        changed_.notify_all();
    }

    // Waits until predicate(counters) holds; false on timeout.
    template <class Predicate>
    bool wait(Predicate&& predicate, std::chrono::milliseconds timeout) const {
        std::unique_lock lock(mutex_);
        return changed_.wait_for(lock, timeout, [&] { return predicate(counters_); });
    }

private:
    mutable std::mutex mutex_;
    mutable std::condition_variable changed_;
    EndpointCounters counters_;
};

}  // namespace armada::dds
