#pragma once

// `armada robot`'s configuration (docs/configuration.md, "robot").

#include <array>
#include <cstdint>
#include <string>

#include "armada/config/common_settings.hpp"
#include "armada/config/yaml_reader.hpp"
#include "armada/sim/engine.hpp"
#include "armada/sim/failure_mix.hpp"

namespace armada::config {

struct Workspace {
    std::array<double, 3> min{-0.5, -0.5, 0.0};
    std::array<double, 3> max{0.5, 0.5, 0.6};
};

// Who commands the arm (docs/robot.md, "Policies"). nearest_neighbour:
// cloning over the simulation's demonstrations (`sim.demos`; backend sim
// only); torchscript: the learned visuomotor policy of `policy.file` (armada
// policy train); external: a policy process answers each Observation with a
// PolicyAction and publishes the embeddings itself.
enum class PolicyKind { nearest_neighbour, torchscript, external };
inline constexpr std::array<Choice<PolicyKind>, 3> policy_kinds{{{"nearest_neighbour", PolicyKind::nearest_neighbour},
                                                                 {"torchscript", PolicyKind::torchscript},
                                                                 {"external", PolicyKind::external}}};

struct PolicySettings {
    PolicyKind kind = PolicyKind::nearest_neighbour;
    std::string file;         // torchscript
    int action_samples = 16;  // chunks of 8 actions published every 2 steps for STAC; 0: none
    // external: how long after an Observation its PolicyAction may come; later, the arm holds.
    double deadline_ms = 100.0;
};

struct SimBackendSettings {
    sim::Engine engine = sim::Engine::mujoco;
    std::string demos;             // folder from `armada sim demos` (episodes/*.json)
    std::uint32_t seed = 1;        // episode n runs the scene of seed + n
    int embedding_dim = 64;        // the random-feature encoder's (as `armada sim demos --embedding-dim`)
    std::string encoder;           // an ONNX encoder instead (as `armada sim demos --encoder`)
    sim::FailureOptions failures;  // sim.failures: the injected failure mix
};

// What the node drives (docs/robot.md, "Backends"). sim: the simulated
// world in this process; external: an arm driver process on the arm_state,
// camera_frames and arm_command topics; plugin: a shared library
// implementing RobotBackend (armada/robot/backend_plugin.hpp).
enum class Backend { sim, external, plugin };
inline constexpr std::array<Choice<Backend>, 3> backends{
    {{"sim", Backend::sim}, {"external", Backend::external}, {"plugin", Backend::plugin}}};

struct ExternalBackendSettings {
    // No arm_state for this long (or its writer's liveliness lost): the driver
    // is silent and the arm holds; the same for camera_frames.
    double timeout_ms = 200.0;
    double camera_timeout_ms = 500.0;
};

struct PluginBackendSettings {
    std::string path;         // the shared library
    std::string config_yaml;  // plugin.config, handed to the plugin as YAML text
};
// node: the node's policy publishes the embeddings; external: another
// process (a Python policy) publishes them for this robot (docs/robot.md).
enum class EmbeddingSource { node, external };
inline constexpr std::array<Choice<EmbeddingSource>, 2> embedding_sources{
    {{"node", EmbeddingSource::node}, {"external", EmbeddingSource::external}}};

struct RobotConfig {
    CommonSettings common;
    std::string robot_id;
    std::string task;
    std::string policy_version = "v1";
    Backend backend = Backend::sim;
    EmbeddingSource embeddings = EmbeddingSource::node;
    double control_rate_hz = 10.0;
    int max_steps = 300;  // episode length cap L
    int episodes = 0;     // episodes to run, then exit; 0: until stopped
    double pause_between_episodes_s = 0.5;
    // After the last episode, how long the node waits for a reviewer's verdict
    // on an episode that ended without one (so the store keeps it).
    double review_wait_s = 3.0;
    // Before the first episode: wait until this many readers (a recorder, an
    // operator console) subscribe to the observations, and, when asked, until
    // a FLOAT service subscribes to the embeddings; start anyway after timeout.
    int start_wait_for_observers = 0;
    bool start_wait_for_detector = false;
    double start_timeout_s = 10.0;
    std::string data_dir = "episodes";  // the episode store; empty: none
    // Where the episode counter lives (episode_store::read_episode_counter);
    // empty: $STATE_DIRECTORY (systemd's StateDirectory), else none.
    std::string state_dir;
    double rewind_max_speed_mps = 0.25;
    double rewind_max_accel_mps2 = 1.0;
    double teleop_max_speed_mps = 0.5;
    double teleop_deadline_ms = 200.0;      // hold still when no command arrives for this long
    double teleop_reassign_after_s = 10.0;  // held that long without commands: ask for another operator
    Workspace workspace;
    int camera_width = 96;
    int camera_height = 96;
    int jpeg_quality = 90;
    PolicySettings policy;
    SimBackendSettings sim;
    ExternalBackendSettings external;
    PluginBackendSettings plugin;
};

Result<RobotConfig> load_robot_config(const std::string& path);

}  // namespace armada::config
