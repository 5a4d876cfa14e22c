#pragma once

// `armada record`: every armada topic (or a configured subset) to MCAP files
// (cdr messages, omgidl schemas holding the IDL text, one channel per topic,
// zstd chunks, indexes and a summary: armada::mcap), and each observation's
// camera frames and end-effector pose again as Foxglove's well-known types
// (foxglove_views.hpp; foxglove_views: false turns them off). DDS callbacks only copy
// the serialized sample into a queue; one thread writes. Each chunk is on disk
// when it is written, so a killed recorder leaves a file readable up to its
// last chunk; SIGINT closes the file with its summary. A file that cannot be
// written is reported, the recorder keeps running and tries a new file.
// Files rotate by size and age; retention removes the oldest closed ones.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "armada/common/loop_watch.hpp"
#include "armada/common/result.hpp"
#include "armada/config/record_config.hpp"

namespace armada::record {

struct RecorderSummary {
    std::vector<std::string> files;                 // written (closed) and the open one
    std::vector<std::string> removed;               // by retention (record/retention.hpp)
    std::map<std::string, std::uint64_t> messages;  // per channel: armada topics and Foxglove views
    std::uint64_t bytes = 0;                        // message bytes
    // Observations recorded raw without Foxglove views: bytes that are not an
    // Observation, a robot id no topic name can hold, or past the robot cap.
    std::uint64_t views_skipped = 0;
    std::uint64_t dropped_queue_full = 0;    // arrived faster than the disk took them
    std::uint64_t dropped_write_failed = 0;  // lost to a write error
    std::string last_error;
};

class Recorder {
public:
    static Result<std::unique_ptr<Recorder>> start(const config::RecordConfig& config);
    ~Recorder();
    Recorder(const Recorder&) = delete;
    Recorder& operator=(const Recorder&) = delete;

    // Stops the readers, writes what is queued and closes the file.
    RecorderSummary stop();
    RecorderSummary summary() const;

    // Its worker loops' beats, for the watchdog (systemd::serve_until_shutdown).
    const LoopWatch& loops() const;

    class Impl;

private:
    explicit Recorder(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace armada::record
