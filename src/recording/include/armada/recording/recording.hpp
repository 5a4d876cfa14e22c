#pragma once

// The typed contents of one or more MCAP recordings made by `armada record`:
// every message of the topics analysis and export need, decoded from its CDR,
// in log-time order across files. Messages that do not decode are counted and
// named, not fatal; a file that is not a readable MCAP file is an Error naming
// it; a file cut short (a killed recorder) gives what its complete chunks hold.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <armada/msg/detection.h>
#include <armada/msg/episode.h>
#include <armada/msg/fleet.h>
#include <armada/msg/perception.h>

#include "armada/common/result.hpp"

namespace armada::recording {

template <class T>
struct Stamped {
    std::uint64_t log_time = 0;  // when the recorder received it, ns
    T msg;
};

struct LoadOptions {
    bool observations = true;  // false: skip the camera topic (analysis needs no images)
    std::function<void(std::size_t files_read, std::size_t files)> progress;
};

struct Recording {
    std::vector<std::string> files;
    std::vector<Stamped<msg::Observation>> observations;
    std::vector<Stamped<msg::PolicyEmbedding>> embeddings;
    std::vector<Stamped<msg::FloatIndex>> indices;
    std::vector<Stamped<msg::FailureAlert>> alerts;
    std::vector<Stamped<msg::ThresholdState>> thresholds;
    std::vector<Stamped<msg::InterventionRequest>> requests;
    std::vector<Stamped<msg::OperatorStatus>> operators;
    std::vector<Stamped<msg::Assignment>> assignments;
    std::vector<Stamped<msg::EpisodeEvent>> events;
    std::uint64_t start_time = 0;  // first and last log time of any message
    std::uint64_t end_time = 0;
    std::uint64_t undecodable = 0;      // messages whose bytes are not their channel's type
    std::vector<std::string> warnings;  // cut-short files, undecodable messages (the first few), by file
};

// The .mcap files named: a folder stands for the .mcap files in it, in name order.
Result<std::vector<std::string>> recording_files(const std::vector<std::string>& paths);

Result<Recording> load(const std::vector<std::string>& paths, const LoadOptions& options = {});

}  // namespace armada::recording
