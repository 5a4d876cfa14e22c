#include "armada/common/shutdown.hpp"

#include <unistd.h>
#include <cerrno>
#include <condition_variable>
#include <csignal>
#include <mutex>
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

int wake_pipe[2] = {-1, -1};

// Async-signal-safe: only write(2). Whichever thread the signal lands on
// (libraries may start threads before install()), the process is not killed.
void on_signal(int) {
    const char byte = 1;
    [[maybe_unused]] const auto written = write(wake_pipe[1], &byte, 1);
}

}  // namespace

void Shutdown::install() {
    static std::once_flag once;
    std::call_once(once, [] {
        shared_state();  // constructed before the waiter thread can touch it
        if (pipe(wake_pipe) != 0) {
            return;
        }
        struct sigaction action {};
        action.sa_handler = on_signal;
        sigemptyset(&action.sa_mask);
        action.sa_flags = SA_RESTART;
        sigaction(SIGINT, &action, nullptr);
        sigaction(SIGTERM, &action, nullptr);
        std::thread([] {
            char byte = 0;
            while (read(wake_pipe[0], &byte, 1) < 0 && errno == EINTR) {
            }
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
