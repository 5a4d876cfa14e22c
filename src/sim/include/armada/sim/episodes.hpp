#pragma once

// Whole episodes: scripted demonstrations and policy rollouts, with their
// per-step embeddings and ground truth, saved as JSON (+ .npy embeddings) and
// replayable bit for bit from seed and actions.

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/sim/camera.hpp"
#include "armada/sim/controllers.hpp"

namespace armada::sim {

// Batches of action chunks the policy predicts, sampled without executing
// them every chunk() steps of the policy (before that step's action):
// what STAC compares.
struct ActionSampling {
    int count = 0;                                    // chunks per batch; 0: none
    int horizon = 8;                                  // actions per chunk (the prediction horizon)
    int every = NearestNeighbourPolicy::chunk_steps;  // steps between batches: the policy's chunk()
};

struct EpisodeRecord {
    Engine engine = Engine::mujoco;
    Task task = Task::pick_place;
    std::uint32_t seed = 0;
    bool expert = false;
    FailureOptions failures;
    std::vector<Action> actions;
    std::vector<std::vector<float>> embeddings;  // one per step, after the step's action
    // The random-feature encoder's embeddings too, when `embeddings` are the
    // policy's own latent (the random-embedding baseline); else empty.
    std::vector<std::vector<float>> encoder_embeddings;
    Demonstration demonstration;  // features before each action, and the action
    bool success = false;
    int failure_step = -1;  // ground truth: when it became a failure
    FailureMode failure = FailureMode::none;
    std::string source;  // the file it was read from, if any
    ActionSampling sampling;
    // One row per sampling time: count x horizon x (dx, dy, dz, gripper), flattened.
    std::vector<std::vector<float>> action_samples;
    int steps() const { return static_cast<int>(actions.size()); }
};

int default_max_steps(Task task);

// The policy's action for the world's next step, with the episode's injected
// policy failures (wrong target, stall) applied: offline rollouts and the
// robot node's simulation backend run the same policy.
Action policy_action(World& world, ImitationPolicy& policy);

// The object the policy goes for: a distractor once a planned wrong-target failure strikes.
int policy_target(const SceneState& state);

// How far the task is from done (metres): falls as an episode progresses.
double remaining_work(const SceneState& state);

// Ground truth for a live rollout that a human interrupted: whether the policy,
// left alone from this scene (copies of world and policy), finishes the task
// within steps_left.
bool policy_would_succeed(World world, const ImitationPolicy& policy, int steps_left);

EpisodeRecord run_expert_episode(Task task, std::uint32_t seed, const Encoder& encoder, int max_steps,
                                 Engine engine = Engine::mujoco);
// Embeddings: the policy's own latent where it has one, else the encoder's.
EpisodeRecord run_policy_episode(Task task, std::uint32_t seed, ImitationPolicy& policy, const FailureOptions& failures,
                                 const Encoder& encoder, int max_steps, const ActionSampling& sampling = {},
                                 Engine engine = Engine::mujoco);

// The scene after every step (index 0: the start), replaying seed and actions.
std::vector<SceneState> replay(const EpisodeRecord& record);

// The failure options as episode files, study summaries and robot
// configurations (sim.failures) write them; read back with every key required.
nlohmann::json failure_json(const FailureOptions& failures);
FailureOptions failure_options(
    const nlohmann::json& json);  // throws nlohmann::json::exception, or std::invalid_argument on an unknown mode

Result<void> write_episode(const EpisodeRecord& record, const std::string& json_path);
Result<EpisodeRecord> read_episode(const std::string& json_path);

// Every episode_*.json in a folder, in name order.
Result<std::vector<EpisodeRecord>> read_episodes(const std::string& folder);

// What nearest-neighbour cloning imitates: the successful expert episodes
// of a `armada sim demos` folder (<folder>/episodes).
struct DemonstrationSet {
    Task task = Task::pick_place;
    Engine engine = Engine::mujoco;  // the world they were recorded in
    std::vector<Demonstration> demonstrations;
    int samples = 0;  // their steps, summed
    int longest = 0;  // L: the longest one's steps
};
// Fails when the folder holds none, episodes of both engines, or (given
// `task`) episodes of another task.
Result<DemonstrationSet> read_demonstrations(const std::string& folder, std::optional<Task> task = std::nullopt);

// How an episode ended, as summaries count it: "success", "policy" (a
// failure nobody injected) or the injected failure's mode.
std::string outcome_name(const EpisodeRecord& record);

// Successful demonstrations as a Diffusion Policy ReplayBuffer (the layout
// `armada export` writes): row i is the scene after step i (row 0: the
// start) seen by both cameras (RGB), the arm's pose, and the expert's intended action from there
// as an absolute target; action_mode HUMAN. What `armada policy train` reads.
Result<int> write_demonstrations_zarr(const std::vector<EpisodeRecord>& records, const std::string& path,
                                      int camera_width = 96, int camera_height = 96);

// A grid of side and wrist frames across the episode, for a person to look at.
cv::Mat contact_sheet(const EpisodeRecord& record, int columns = 8);

}  // namespace armada::sim
