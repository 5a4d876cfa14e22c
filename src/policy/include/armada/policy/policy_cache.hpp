#pragma once

// Learned policies trained on first use and kept: a request (task,
// demonstrations, shape, training options) names its file by a hash of
// everything that shapes the weights — the demonstrations' actions and first
// rendered frames included, so a change to the simulation's cameras retrains.

#include <functional>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/policy/training.hpp"
#include "armada/policy/visuomotor_policy.hpp"
#include "armada/sim/episodes.hpp"

namespace armada::policy {

struct PolicyRequest {
    std::string task;
    std::vector<sim::EpisodeRecord> demonstrations;  // scripted; the successful ones are used
    PolicyShape shape;
    TrainingOptions training;
    int camera_width = 96, camera_height = 96;
    std::string cache_dir;  // empty: default_cache_dir()
};

struct CachedPolicy {
    VisuomotorPolicy policy;
    std::string path;
    bool trained_now = false;  // false: loaded from the cache
};

// $ARMADA_CACHE_DIR, else $XDG_CACHE_HOME/armada, else ~/.cache/armada.
std::string default_cache_dir();

Result<CachedPolicy> cached_policy(const PolicyRequest& request);

// The default learned policy of a simulated task (the demo's, the adaptation
// study's): trained on the scripted demonstrations of scene seeds
// 1..demonstrations — the detection study's with its default seed, so one
// training serves all three.
struct ScriptedPolicyRequest {
    std::string task;
    sim::Engine engine = sim::Engine::mujoco;  // the world the demonstrations are recorded and rendered in
    int demonstrations = 200;
    TrainingOptions training;
    std::string cache_dir;                                        // empty: default_cache_dir()
    std::function<void(int done, int total)> recording_progress;  // demonstrations run so far
};
Result<CachedPolicy> scripted_task_policy(const ScriptedPolicyRequest& request);

// The policy's latent after every step of a recorded episode (replayed and
// re-rendered): how a new policy re-embeds its expert library.
Result<std::vector<std::vector<float>>> embed_steps(const VisuomotorPolicy& policy, const sim::EpisodeRecord& record,
                                                    int camera_width = 96, int camera_height = 96);

}  // namespace armada::policy
