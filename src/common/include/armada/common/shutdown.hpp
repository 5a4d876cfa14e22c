#pragma once

// SIGINT/SIGTERM handling for long-running commands: the signals are blocked
// in every thread (install before creating DDS participants, whose threads
// inherit the mask) and received by one waiter thread, so services can wait
// on a condition instead of polling a flag from a signal handler.

#include <chrono>

namespace armada {

class Shutdown {
public:
    // Blocks SIGINT and SIGTERM process-wide and starts the waiter. Call once, early.
    static void install();
    static bool requested();
    // True when shutdown was requested before the timeout.
    static bool wait_for(std::chrono::milliseconds timeout);
    // Lets code other than a signal ask for shutdown (e.g. a fatal error).
    static void request();
};

}  // namespace armada
