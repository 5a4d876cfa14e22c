#pragma once

// The alerts this service raised, kept on disk. A restarted service (after a
// crash, a SIGKILL, a power cut) replays the robots' durable history and
// crosses the same thresholds again; the journal keeps it from alerting a
// robot twice for one segment of an episode. One line per alert, appended and
// synced after the alert went out; the newest `kept` are remembered.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include <armada/msg/detection.h>

#include "armada/common/result.hpp"

namespace armada::float_service {

class AlertJournal {
public:
    static constexpr std::size_t kept = 4096;

    // A missing file starts empty. Only the file's last 1 MiB is read; a line
    // it cannot parse (one torn by a power cut mid-append) is skipped and
    // counted. An error when the file cannot be read or opened for appending.
    static Result<std::unique_ptr<AlertJournal>> open(std::string path);
    ~AlertJournal();
    AlertJournal(const AlertJournal&) = delete;
    AlertJournal& operator=(const AlertJournal&) = delete;

    // The journal of the service whose calibration is `state_file`: `<state_file>.alerts`.
    static std::string beside(const std::string& state_file) { return state_file + ".alerts"; }

    // Raised before for the same robot, segment and episode (its number, and
    // the stamp of its first embedding: a robot that numbers its episodes
    // from 1 again is not mistaken for the last run).
    bool raised(const msg::FailureAlert& alert, std::int64_t episode_started_ns) const;
    // Appended and synced; compacted to the newest `kept` now and then.
    Result<void> record(const msg::FailureAlert& alert, std::int64_t episode_started_ns);

    std::size_t size() const;
    std::size_t skipped_lines() const { return skipped_lines_; }
    const std::string& path() const { return path_; }

private:
    AlertJournal(std::string path, int fd);
    void remember(std::string key);
    Result<void> compact();

    std::string path_;
    int fd_;
    mutable std::mutex mutex_;
    std::set<std::string> keys_;
    std::deque<std::string> order_;
    std::size_t appended_since_compaction_ = 0;
    std::size_t skipped_lines_ = 0;
};

}  // namespace armada::float_service
