#include "armada/common/shutdown.hpp"

#include <csignal>
#include <condition_variable>
#include <mutex>
#include <pthread.h>
#include <thread>

namespace armada {

namespace {

std::mutex shutdown_mutex;
std::condition_variable shutdown_changed;
bool shutdown_requested = false;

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
    std::lock_guard lock(shutdown_mutex);
    return shutdown_requested;
}

bool Shutdown::wait_for(std::chrono::milliseconds timeout) {
    std::unique_lock lock(shutdown_mutex);
    return shutdown_changed.wait_for(lock, timeout, [] { return shutdown_requested; });
}

void Shutdown::request() {
    {
        std::lock_guard lock(shutdown_mutex);
        shutdown_requested = true;
    }
    shutdown_changed.notify_all();
}

}  // namespace armada
