#pragma once

// SIGINT/SIGTERM handling for long-running commands: a handler that only
// writes to a pipe, and one waiter thread that turns it into a condition, so
// services wait on a condition instead of polling a flag. A handler (not a
// blocked mask) because a library may have started threads before install().

#include <chrono>

namespace armada {

class Shutdown {
public:
    // Installs the SIGINT/SIGTERM handler and starts the waiter. Call once, early.
    static void install();
    static bool requested();
    // True when shutdown was requested before the timeout.
    static bool wait_for(std::chrono::milliseconds timeout);
    // Lets code other than a signal ask for shutdown (e.g. a fatal error).
    static void request();
};

}  // namespace armada
