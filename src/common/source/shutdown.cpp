#include "armada/common/shutdown.hpp"

#include <csignal>
#include <condition_variable>
#include <mutex>
#include <pthread.h>
#include <thread>

namespace armada {

namespace {

struct ShutdownState {
    std::mutex mutex;
    std::condition_variable changed;
    bool requested = false;
};

// Never destroyed: the signal thread may still be inside notify_all() while
// main() returns and static destructors run.
ShutdownState& shared_state() {
    static auto* state = new ShutdownState;
    return *state;
}

sigset_t shutdown_signals() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    return set;
}

}  // namespace

void Shutdown::install() {
    static std::once_flag once;
    std::call_once(once, [] {
        shared_state();  // constructed before the signal thread can touch it
        sigset_t set = shutdown_signals();
        pthread_sigmask(SIG_BLOCK, &set, nullptr);
        std::thread([set] {
            int signal = 0;
            sigwait(&set, &signal);
            request();
        }).detach();
    });
}

bool Shutdown::requested() {
    auto& state = shared_state();
    std::lock_guard lock(state.mutex);
    return state.requested;
}

bool Shutdown::wait_for(std::chrono::milliseconds timeout) {
    auto& state = shared_state();
    std::unique_lock lock(state.mutex);
    return state.changed.wait_for(lock, timeout, [&state] { return state.requested; });
}

void Shutdown::request() {
    auto& state = shared_state();
    {
        std::lock_guard lock(state.mutex);
        state.requested = true;
    }
    state.changed.notify_all();
}

}  // namespace armada
