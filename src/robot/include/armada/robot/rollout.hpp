#pragma once

// One robot's rollouts, without DDS: the state machine of docs/robot.md
//
//   IDLE -> POLICY -(alert)-> REWINDING -> WAITING_FOR_OPERATOR -(assigned)-> SCENE_RESET
//        -(take over)-> TELEOP -(hand back | false alarm)-> POLICY, or a verdict ends the episode;
//   HOLDING: commands stopped, the operator was lost, or the step cap came during a takeover.
//
// The node feeds it alerts, the queue's assignments and operator statuses,
// operator events and teleop commands, stamped on arrival; calls tick() once
// per control period and publishes what it produced (take_outputs()).
// Everything runs on the node's control thread. The operator session is the
// RobotSession's: the mode machine reacts to its events.

#include <armada/msg/control.h>
#include <armada/msg/detection.h>
#include <armada/msg/episode.h>
#include <armada/msg/fleet.h>
#include <armada/msg/perception.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armada/episode_store/episode_store.hpp"
#include "armada/fleet/robot_session.hpp"
#include "armada/messages/episodes.hpp"
#include "armada/robot/episode_journal.hpp"
#include "armada/robot/policy.hpp"
#include "armada/robot/rewind_player.hpp"
#include "armada/robot/teleop_follower.hpp"

namespace armada::robot {

enum class Mode {
    idle,
    policy,
    rewinding,
    waiting_for_operator,
    scene_reset,
    teleop,
    holding,
    finished  // ran its configured number of episodes
};

enum class HoldReason { none, command_deadline, operator_lost, step_cap };

const char* mode_name(Mode mode);
const char* hold_reason_name(HoldReason reason);
msg::RobotMode to_message(Mode mode);

struct RolloutSettings {
    std::string robot_id;
    std::string task;
    std::string policy_version = "v1";
    std::string backend = "sim";
    int max_steps = 300;  // L
    int episodes = 0;     // 0: until stopped
    std::uint32_t first_episode = 0;
    double control_period_s = 0.1;
    double pause_between_episodes_s = 0.5;
    double rewind_max_speed_mps = 0.25;
    double rewind_max_accel_mps2 = 1.0;
    double teleop_max_speed_mps = 0.5;
    std::int64_t teleop_deadline_ns = 200'000'000;
    // Held this long without commands from a live operator: ask for another one.
    std::int64_t reassign_after_ns = 10'000'000'000;
    Vec3 workspace_min = Vec3(-0.5, -0.5, 0.0);
    Vec3 workspace_max = Vec3(0.5, 0.5, 0.6);
    bool publish_embeddings = true;  // false: an external policy process publishes them
    int jpeg_quality = 90;
    std::string data_dir;        // the episode store; empty: none
    std::string counter_file;    // the episode counter (episode_store::write_episode_counter); empty: none
    std::string request_prefix;  // request ids: unique across restarts of the robot
};

struct RolloutOutputs {
    std::optional<msg::Observation> observation;
    std::optional<msg::PolicyEmbedding> embedding;
    std::optional<msg::RobotState> state;
    std::optional<msg::RewindReference> reference;
    std::vector<msg::EpisodeEvent> events;
    fleet::QueueOutputs queue;  // the request, its withdrawal and acknowledgements
};

struct RolloutCounters {
    std::uint64_t episodes = 0;
    std::uint64_t successes = 0;
    std::uint64_t alerts = 0;
    std::uint64_t ignored_alerts = 0;  // for another episode or segment, or while not under policy
    std::uint64_t takeovers = 0;
    std::uint64_t policy_steps = 0;
    std::uint64_t intervention_steps = 0;
    std::uint64_t store_errors = 0;
    std::uint64_t reviews = 0;               // verdicts a reviewer gave an episode after it ended
    std::uint64_t failed_moves = 0;          // control periods the backend could not execute
    std::uint64_t interrupted_episodes = 0;  // ended by a backend failing move after move
    std::uint64_t stored_embeddings = 0;     // a policy process's, written to the store with their steps
    std::uint64_t refused_embeddings = 0;    // for another task, version or a later episode, a step not taken,
                                             // empty or not finite
    TeleopCounters teleop;
};

class Rollout {
public:
    Rollout(RolloutSettings settings, RobotBackend& backend, Policy& policy);

    void tick(std::int64_t now);
    void on_alert(const msg::FailureAlert& alert, std::int64_t now);
    void on_assignment(const msg::Assignment& assignment, std::int64_t now);
    void on_operator_status(const msg::OperatorStatus& status, std::int64_t now);
    void on_operator_event(const msg::EpisodeEvent& event, std::int64_t now);
    void on_teleop(const msg::TeleopCommand& command, std::int64_t now);
    // A policy process's embedding of one of this robot's steps (embeddings:
    // external): stored with the step, so that the store holds what FLOAT saw.
    void on_embedding(const msg::PolicyEmbedding& embedding);
    // Ends a running episode as interrupted (the node is stopping).
    void stop(std::int64_t now);

    RolloutOutputs take_outputs();
    Mode mode() const { return mode_; }
    HoldReason hold_reason() const { return hold_; }
    int step() const { return step_; }
    std::uint32_t segment() const { return segment_; }
    const msg::EpisodeRef& episode() const { return ref_; }
    const RolloutCounters& counters() const { return counters_; }
    const fleet::RobotSession& session() const { return session_; }
    // The simulation's answer at the latest alert of this episode: would the
    // policy, left alone from there, have finished? nullopt before an alert
    // and on backends that cannot tell (the sim_state debug topic carries it).
    std::optional<bool> alert_counterfactual() const { return alert_counterfactual_; }
    // The last episode ended without a verdict, carried its ground truth (a
    // simulated reviewer judges from it) and nobody has judged it yet.
    bool awaiting_review() const { return journal_.awaiting_review(); }
    // The last store problem, empty when none (the node reports it once).
    const std::string& store_problem() const { return journal_.problem(); }

private:
    struct Frames {
        std::vector<std::uint8_t> side_jpeg;
        std::vector<std::uint8_t> wrist_jpeg;
        CameraFrames images;
    };

    void start_episode(std::int64_t now);
    void policy_step(std::int64_t now);
    void rewind_step(std::int64_t now);
    void teleop_step(std::int64_t now);
    void hold_still(std::int64_t now);
    void finish_rewind(std::int64_t now);
    void start_teleop(std::int64_t now);
    void continue_policy(std::int64_t now, const char* why);
    void hold(HoldReason reason, std::int64_t now);
    void apply_session_events(std::int64_t now);
    void session_started(const msg::Assignment& assignment, std::int64_t now);
    void session_ended(const fleet::RobotSessionEvent& ended, std::int64_t now);
    bool with_operator() const;
    void end_episode(std::int64_t now, msg::EndReason reason, msg::Verdict verdict, const std::string& verdict_source);
    void abandon_episode(std::int64_t now, const std::string& why);
    // An episode has ended (counted): idle until the next one, or finished after the last.
    void after_episode(std::int64_t now);
    // A backend that fails move after move (a driver fault, a physics error)
    // must not hold an episode forever: after max_failed_moves in a row it
    // ends, interrupted, and the next one starts afresh.
    void on_move(std::int64_t now, const Result<void>& moved, const char* what);
    msg::GroundTruth ground_truth() const;

    // Captures and publishes the views; null when the cameras failed.
    std::shared_ptr<const Frames> observe(std::int64_t now);
    void record_step(std::int64_t now, episode_store::ControlSource source, const Vec3& displacement, double gripper);
    msg::EpisodeEvent& emit_event(msg::EpisodeEventKind kind, msg::Verdict verdict, std::int64_t now);
    void store_event(const nlohmann::json& event);
    void publish_state(std::int64_t now);
    Vec3 clamp_to_workspace(const Vec3& target) const;

    RolloutSettings settings_;
    double motion_dt_;  // the arm's time per step, for speed and acceleration limits
    RobotBackend& backend_;
    Policy& policy_;
    RolloutOutputs out_;
    RolloutCounters counters_;
    EpisodeJournal journal_;
    RewindPlayer rewind_;
    TeleopFollower teleop_;

    Mode mode_ = Mode::idle;
    bool finish_published_ = false;  // the last RobotState, with the mode episode done
    HoldReason hold_ = HoldReason::none;
    std::uint32_t next_episode_;
    std::string counter_error_;    // the last one logged
    std::string start_error_;      // why the last episode could not start, logged once
    std::string camera_error_;     // the same for the cameras
    std::string embedding_error_;  // why the last policy process embedding was refused, logged once
    std::int64_t next_start_ns_ = 0;
    std::uint64_t event_counter_ = 0;
    int failed_moves_in_a_row_ = 0;

    // The running episode.
    msg::EpisodeRef ref_;
    std::uint32_t segment_ = 0;
    int step_ = 0;
    std::int64_t episode_started_ns_ = 0;
    std::vector<ArmState> poses_;                        // [t]: after step t; [0]: the start
    std::vector<std::shared_ptr<const Frames>> frames_;  // [t]: the views after step t (rewind references)
    std::shared_ptr<const Frames> last_seen_;            // the newest views, what the policy acts on
    messages::StepKey seen_key_;                         // the step of the newest views
    std::int64_t first_seen_ns_ = 0;                     // when they were first observed
    int human_floor_ = 0;                                // the last human step: never rewound through
    bool policy_only_ = true;
    int intervention_steps_ = 0;
    struct StepAction {
        std::array<double, 4> action{};  // displacement xyz, gripper command
        episode_store::ControlSource source = episode_store::ControlSource::robot;
    };
    std::vector<StepAction> actions_;  // [t]: what produced step t, on its Observations
    nlohmann::json alerts_ = nlohmann::json::array();
    std::optional<bool> policy_would_succeed_;      // ground truth at the first alert
    std::optional<bool> alert_counterfactual_;      // the same at the latest alert
    std::optional<ActionSamples> pending_samples_;  // sampled before this step's action, sent with its embedding

    // The alert being handled and its rewind.
    std::optional<msg::FailureAlert> alert_;
    std::int64_t alert_received_ns_ = 0;
    int rewind_target_ = 0;
    int segment_start_ = 0;  // the step the current segment continues from (t* of the rewind that began it)
    std::int64_t rewind_started_ns_ = 0;
    std::int64_t rewind_path_done_ns_ = 0;  // when the last command of the rewind went out; 0: not yet

    // The operator session.
    fleet::RobotSession session_;
    bool scene_reset_done_ = false;
    std::int64_t holding_since_ns_ = 0;
};

}  // namespace armada::robot
