#pragma once

// A session core (RobotSession, OperatorSession) on a thread of its own
// behind its DDS link: the one way both agents change their session.
//
// A change runs under one lock, and what it produced is written under it
// too: a withdrawal disposes the request's instance, so it must not overtake
// the request written after it. A failed write is logged, not returned: the
// session has changed all the same. The session's events are reported once
// the lock is released, so a callback may call the agent again.

#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

#include "armada/common/clock.hpp"
#include "armada/common/result.hpp"
#include "armada/common/task_thread.hpp"

namespace armada::fleet {

template <class Session, class Link>
class SessionDriver {
public:
    using Event = typename decltype(std::declval<Session&>().take_events())::value_type;

    // `who` names the session in the log ("robot 'r1'").
    SessionDriver(Session session, std::string who, std::function<void(const Event&)> report)
        : session_(std::move(session)), who_(std::move(who)), report_(std::move(report)) {}
    ~SessionDriver() { stop(); }
    SessionDriver(const SessionDriver&) = delete;
    SessionDriver& operator=(const SessionDriver&) = delete;

    // Starts the link (`start_link()` returns Result<unique_ptr<Link>>) under
    // the lock: samples that arrive while it starts (durable history) wait for
    // it. On failure nothing they posted changes the session.
    template <class Start>
    Result<void> attach(Start&& start_link) {
        std::unique_lock lock(mutex_);
        auto started = start_link();
        if (!started) {
            lock.unlock();
            thread_.stop();  // the tasks it runs find no link
            return started.error();
        }
        link_ = std::move(started).value();
        return success();
    }

    // Runs `change(session)` under the lock, writes what it produced, reports its events; returns what it returned.
    template <class F>
    auto apply(F&& change) {
        std::unique_lock lock(mutex_);
        return apply_locked(lock, change);
    }

    // `change` on the driver's thread, for what the link received (nothing
    // once the link is gone).
    void post(std::function<void(Session&)> change) {
        thread_.post([this, change = std::move(change)] {
            std::unique_lock lock(mutex_);
            if (!link_) {
                return;
            }
            apply_locked(lock, [&](Session& s) {
                change(s);
                return 0;
            });
        });
    }

    template <class F>
    auto read(F&& f) const {
        std::lock_guard lock(mutex_);
        return f(session_);
    }

    // session.tick(now) every `period` from now on: what time alone changes
    // (an offer lapsing, a request stuck) happens with no sample arriving.
    void start_ticking(std::chrono::milliseconds period) {
        ticker_ = std::thread([this, period] {
            std::unique_lock lock(ticker_mutex_);
            while (!ticker_stopping_) {
                ticker_wakeup_.wait_for(lock, period);
                if (!ticker_stopping_) {
                    post([](Session& s) { s.tick(now_ns()); });
                }
            }
        });
    }

    // Runs what was posted and takes no more; then `last_words` (under the
    // lock) may write once more before the link goes. Idempotent.
    void stop(const std::function<void(Session&, Link&)>& last_words = {}) {
        {
            std::lock_guard lock(ticker_mutex_);
            ticker_stopping_ = true;
        }
        ticker_wakeup_.notify_all();
        if (ticker_.joinable()) {
            ticker_.join();
        }
        thread_.stop();
        std::unique_lock lock(mutex_);
        if (link_ && last_words) {
            last_words(session_, *link_);
        }
        auto link = std::move(link_);
        lock.unlock();
        link.reset();  // its destructor waits for acknowledgements: not under the lock
    }

private:
    template <class F>
    auto apply_locked(std::unique_lock<std::mutex>& lock, F&& change) {
        auto result = change(session_);
        if (auto written = link_ ? link_->write(session_.take_outputs()) : success(); !written) {
            spdlog::error("{}: {}", who_, written.error().message);
        }
        const auto events = session_.take_events();
        lock.unlock();
        for (const auto& e : events) {
            report_(e);
        }
        return result;
    }

    mutable std::mutex mutex_;
    Session session_;
    std::unique_ptr<Link> link_;
    std::string who_;
    std::function<void(const Event&)> report_;
    TaskThread thread_;
    std::thread ticker_;
    std::mutex ticker_mutex_;
    std::condition_variable ticker_wakeup_;
    bool ticker_stopping_ = false;
};

}  // namespace armada::fleet
