#pragma once

// Proof of life from a service's worker loops, for the main thread that
// feeds systemd's watchdog: each loop beats every time round (and at least
// once a second while idle); one silent for longer than a bound is stalled,
// and the watchdog goes unfed so that systemd restarts the service.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>

namespace armada {

class LoopWatch {
public:
    using Clock = std::chrono::steady_clock;

    // A slot per loop, every one added before any loop starts (add is not
    // thread-safe against beat); the index is the loop's to beat.
    std::size_t add(std::string name);
    void beat(std::size_t loop);

    struct Stall {
        std::string loop;
        std::chrono::milliseconds silent;
    };
    // The loop silent the longest, if longer than bound.
    std::optional<Stall> stalled(std::chrono::milliseconds bound, Clock::time_point now = Clock::now()) const;

private:
    struct Slot {
        std::string name;
        std::atomic<Clock::rep> last_beat;
    };
    std::deque<Slot> slots_;  // a deque: its atomics never move
};

}  // namespace armada
