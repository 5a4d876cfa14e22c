#pragma once

// The YAML configuration of every armada service, validated at load.
// docs/configuration.md documents each key; load errors name the file, the
// key and the line (see yaml_reader.hpp).

#include <spdlog/common.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "armada/common/result.hpp"

namespace armada::config {

// Shared by every service.
struct DdsSettings {
    int domain_id = 0;                 // 0..232 (RTPS port formula limit)
    std::string profile = "loopback";  // loopback | lan | discovery-client | path to an XML file
};

struct CommonSettings {
    DdsSettings dds;
    spdlog::level::level_enum log_level = spdlog::level::info;
};

struct ExpertLibrarySettings {
    std::string task;
    std::string policy_version;
    std::string path;            // folder of .npy demonstrations
    std::string inherit_from;    // policy version whose calibration seeds this one
};

// One detector the FLOAT service runs on every episode (FloatIndex.detector = name).
struct DetectorSettings {
    std::string name = "float";              // at most 32 characters
    std::string kind = "float";              // float | stac (needs the robot's action samples) | nearest_neighbour
    double epsilon = 0.1;                    // entropic regularisation on the 1 - cos cost
    int max_iterations = 1000;
    double tolerance = 1e-9;                 // reference precision: POT's L2 marginal error
    double fast_tolerance = 5e-5;            // fast precision: L1 marginal error (lambda within ~1e-5)
    double budget_ms = 0.0;                  // per evaluation; 0: none
    std::string expert_selection = "min";    // min (paper) | balanced_argmin (authors' release)
    std::string precision = "fast";          // fast | reference (float64, cold-started as POT)
    int stride = 1;                          // evaluate every stride-th step
    double rewind_ratio = 0.2;               // epsilon_r of the rewind rule
};

struct FloatServiceConfig {
    CommonSettings common;
    std::string service_id = "float";
    int workers = 2;
    std::vector<DetectorSettings> detectors{DetectorSettings{}};
    // Which detectors raise FailureAlerts: "any" (the OR-combination) or one
    // detector's name (the others run as shadows: indices and calibration only).
    std::string alert_when = "any";
    double delta_initial = 10.0;             // percent
    double delta_step = 2.5;                 // percent per false alarm / missed failure
    std::string state_file = "float-calibration.yaml";
    bool calibration_frozen = false;         // verdicts change nothing (evaluations at a fixed threshold)
    double false_alarm_margin = 0.1;         // MonitorSettings::false_alarm_margin
    // A sample older than this on arrival is replayed history (a restart, a
    // reconnect): every step is evaluated. Fresher ones are live: when the
    // service falls behind, the newest is evaluated and the rest counted.
    double replay_age_ms = 500.0;
    std::vector<std::string> robots;         // robots served; empty: any robot
    int max_robots = 128;
    std::vector<ExpertLibrarySettings> libraries;
    // Libraries not listed are looked up as <library_root>/<task>/<policy_version>/; empty: off.
    std::string library_root;
};

struct DispatchConfig {
    CommonSettings common;
    std::string dispatcher_id = "dispatch";
    std::string policy = "fifo";             // fifo | margin | ageing | fleet_dagger
    double ageing_per_s = 0.01;              // priority gained per second waited (ageing)
    double ack_timeout_s = 5.0;              // unacknowledged assignments are revoked after this
    int ownership_strength = 10;             // the hot standby runs with a lower strength
    // A hot standby names the dispatcher it stands in for; empty: this one is primary.
    std::string standby_for;
    double takeover_after_s = 2.5;           // standby: the primary's heartbeat this old means gone
    double recovery_window_s = 1.0;          // after a start: collect the durable state before deciding
    double republish_period_s = 1.0;         // live assignments again (the topic's deadline is 3 s)
    std::vector<std::string> robots;         // robots served; empty: any
    std::vector<std::string> tasks;          // tasks served; empty: any
};

struct Workspace {
    std::array<double, 3> min{-0.5, -0.5, 0.0};
    std::array<double, 3> max{0.5, 0.5, 0.6};
};

// The simulation backend's world: where its policy's demonstrations are and
// which failures it injects (docs/sim.md).
struct SimBackendSettings {
    // nearest_neighbour: cloning over the demonstrations of `demos`;
    // torchscript: the learned visuomotor policy of `policy_file` (armada policy train).
    std::string policy = "nearest_neighbour";
    std::string policy_file;
    std::string demos;                       // folder from `armada sim demos` (episodes/*.json)
    std::uint32_t seed = 1;                  // episode n runs the scene of seed + n
    int embedding_dim = 64;                  // the random-feature encoder's (as `armada sim demos --embedding-dim`)
    std::string encoder;                     // an ONNX encoder instead (as `armada sim demos --encoder`)
    double slip_rate = 0.0;
    double knock_over_rate = 0.0;
    double stall_rate = 0.0;
    double wrong_target_rate = 0.0;
    double lighting_change_rate = 0.0;
    int distractors = 0;
    std::string force = "none";              // none | slip | knock_over | stall | wrong_target | lighting_change
    int action_samples = 16;                 // chunks of 8 actions published every 2 steps for STAC; 0: none
};

struct RobotConfig {
    CommonSettings common;
    std::string robot_id;
    std::string task;
    std::string policy_version = "v1";
    std::string backend = "sim";
    // node: the node's policy publishes the embeddings; external: another
    // process (a Python policy) publishes them for this robot (docs/robot.md).
    std::string embeddings = "node";
    double control_rate_hz = 10.0;
    int max_steps = 300;                     // episode length cap L
    int episodes = 0;                        // episodes to run, then exit; 0: until stopped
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
    std::string data_dir = "episodes";       // the episode store; empty: none
    double rewind_max_speed_mps = 0.25;
    double rewind_max_accel_mps2 = 1.0;
    double teleop_max_speed_mps = 0.5;
    double teleop_deadline_ms = 200.0;       // hold still when no command arrives for this long
    double teleop_reassign_after_s = 10.0;   // held that long without commands: ask for another operator
    Workspace workspace;
    int camera_width = 96;
    int camera_height = 96;
    int jpeg_quality = 90;
    SimBackendSettings sim;
};

struct OperatorConfig {
    CommonSettings common;
    std::string operator_id;
    std::vector<std::string> tasks;          // empty: serves every task
    std::string device = "simulated";        // simulated | keyboard | spacemouse | force_dimension
    double command_rate_hz = 50.0;
    double scaling = 1.0;
    // The simulated operator: teleop steers the arm with the simulation's
    // recovery controller until the task is done; hold only holds the robot
    // hold_time_s and releases it with `verdict` (queue tests without robots).
    std::string simulated_behaviour = "teleop";
    double hold_time_s = 2.0;
    std::string verdict = "success";         // hold: the verdict it gives
    int hand_back_after_steps = 0;           // teleop: hand back to the policy after this many steps; 0: finish the task
    double teleop_timeout_s = 60.0;          // teleop: give up (verdict failure) after this long
    // teleop: the chance of misjudging whether an alerted robot was really
    // failing (docs/operator.md, "Judgement"); 0 judges as the ground truth says.
    double judgement_error = 0.0;
    std::uint32_t judgement_seed = 1;
};

struct RecordConfig {
    CommonSettings common;
    std::string output_dir = "recordings";
    std::vector<std::string> topics;         // empty: every armada topic
    std::string compression = "zstd";        // zstd | none
    int chunk_size_kb = 1024;
    int rotate_size_mb = 0;                  // 0: no rotation by size
    int rotate_minutes = 0;                  // 0: no rotation by time
};

Result<FloatServiceConfig> load_float_config(const std::string& path);
Result<DispatchConfig> load_dispatch_config(const std::string& path);
Result<RobotConfig> load_robot_config(const std::string& path);
Result<OperatorConfig> load_operator_config(const std::string& path);
Result<RecordConfig> load_record_config(const std::string& path);

// The services `armada config check` knows: float, dispatch, robot, operator, record.
const std::vector<std::string>& service_kinds();
// Validates a file as the given service's configuration; the error lists every issue.
Result<void> check_config(const std::string& kind, const std::string& path);

// ARMADA_DOMAIN_ID and ARMADA_DDS_PROFILE override the file (tests, the demo
// and systemd drop-ins use them); a bad value names the variable.
Result<void> apply_environment(DdsSettings& dds);

}  // namespace armada::config
