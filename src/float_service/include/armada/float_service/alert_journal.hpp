#pragma once

// The alerts this service raised, kept on disk. A restarted service (after a
// crash, a SIGKILL, a power cut) replays the robots' durable history and
// crosses the same thresholds again; the journal keeps it from alerting a
// robot twice for one segment of an episode. One line per alert, appended and
// synced once the alert's readers acknowledged it (a kill before that repeats
// the alert rather than losing it); the newest `kept` are remembered.

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <armada/msg/detection.h>

#include "armada/common/result.hpp"

namespace armada::float_service {

class AlertJournal {
public:
    static constexpr std::size_t kept = 4096;

    // The journal of the service whose calibration is `state_file`: `<state_file>.alerts`.
    static std::string beside(const std::string& state_file) { return state_file + ".alerts"; }

    // A missing file starts empty. Only the file's last 1 MiB is read; a line
    // it cannot parse (one torn by a power cut mid-append) is skipped and
    // counted. An error when the file cannot be read or opened for appending.
    static Result<std::unique_ptr<AlertJournal>> open(std::string path);
    ~AlertJournal();
    AlertJournal(const AlertJournal&) = delete;
    AlertJournal& operator=(const AlertJournal&) = delete;

    // Raised before for the same robot, episode and segment, at an embedding
    // stamped no earlier than `episode_first_seen_ns` (the first of the
    // episode this service saw): a robot that numbers its episodes from 1
    // again is not mistaken for the last run.
    bool raised(const msg::FailureAlert& alert, std::int64_t episode_first_seen_ns) const;
    // Appended and synced; `alert_stamp_ns` is the stamp of the embedding the
    // alert was raised at. A failed append leaves the file as it was.
    Result<void> record(const msg::FailureAlert& alert, std::int64_t alert_stamp_ns);

    std::size_t size() const;
    std::size_t skipped_lines() const { return skipped_lines_; }
    const std::string& path() const { return path_; }
    // The last failure to rewrite the file to its newest `kept` (appends go on).
    std::string compaction_error() const;

private:
    explicit AlertJournal(std::string path);
    void remember(const std::string& key, std::int64_t alert_stamp_ns);
    Result<void> compact();
    Result<void> reopen();

    std::string path_;
    int fd_ = -1;
    mutable std::mutex mutex_;
    std::map<std::string, std::int64_t> stamps_;  // key -> newest alert stamp
    std::map<std::uint64_t, std::string> order_;  // insertion number -> key, oldest first
    std::map<std::string, std::uint64_t> number_of_;
    std::uint64_t next_number_ = 0;
    std::size_t appended_since_compaction_ = 0;
    std::size_t skipped_lines_ = 0;
    std::string compaction_error_;
};

}  // namespace armada::float_service
