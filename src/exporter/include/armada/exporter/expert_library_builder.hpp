#pragma once

// The expert library of one (task, policy version) from what the fleet ran:
// each selected episode's embeddings, steps as they stand after rewinds, one
// (steps x d) float32 .npy per episode, which is the folder format the FLOAT
// service loads (library_root/<task>/<version>/). A library.json beside them
// names the episodes and where they came from.

#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/recording/recording.hpp"

namespace armada::exporter {

enum class DemoSelection {
    policy_success,  // the policy alone finished it (success verdict, no takeover): the default
    success,         // closed with a success verdict, with or without an operator's help
    human,           // every step driven by a human (teleoperated demonstrations)
};

struct DemoEpisode {
    std::string name;  // <robot>_episode_<n>
    std::string source;
    std::vector<std::vector<float>> embeddings;
};

struct CollectedDemos {
    std::vector<DemoEpisode> demos;
    std::vector<std::string> skipped;
};

CollectedDemos demos_from_recording(const recording::Recording& recording, const std::string& task,
                                    const std::string& policy_version, DemoSelection selection);
Result<CollectedDemos> demos_from_store(const std::string& root, const std::string& task,
                                        const std::string& policy_version, DemoSelection selection);

// Writes the folder (replacing it with overwrite); every demonstration must have the same dimension.
Result<void> write_expert_library(const std::string& folder, const std::vector<DemoEpisode>& demos,
                                  const std::string& task, const std::string& policy_version, bool overwrite);

}  // namespace armada::exporter
