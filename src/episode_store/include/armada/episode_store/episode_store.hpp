#pragma once

// The robot's episode store: every step (observation, action, control source)
// and every event (alert, rewind, takeover, verdict) appended as it happens,
// so a killed node loses at most the step it was writing.
//
//   <root>/<robot_id>/episode_<n>/steps.jsonl   one JSON object per line
//   <root>/<robot_id>/episode_<n>/side.jpg.bin  the side camera's JPEG frames, concatenated
//   <root>/<robot_id>/episode_<n>/wrist.jpg.bin the wrist camera's
//   <root>/<robot_id>/episode_<n>/episode.json  the summary, written when the episode ends
//                                               (and rewritten when a reviewer judges it)
//
// A rewind is a line {"kind":"rewind","to":t}: the steps after t leave the
// episode; read_episode() applies it. An embedding that came after its step
// (a policy process's) is a line {"kind":"embedding","step":t,"segment":g,
// "embedding":[...]}, which read_episode() puts on that step. docs/robot.md
// describes every field.

#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "armada/common/result.hpp"

namespace armada::episode_store {

// Who drove a step; the numbers are the Diffusion Policy / ARMADA action_mode.
enum class ControlSource { human = 0, robot = 1, pre_intervention = 2, intervention = 3 };

const char* control_source_name(ControlSource source);
std::optional<ControlSource> parse_control_source(const std::string& name);

struct ImageRef {
    std::uint64_t offset = 0;
    std::uint32_t length = 0;
};

struct StepRecord {
    int step = 0;  // 1-based episode step
    std::uint32_t segment = 0;
    ControlSource source = ControlSource::robot;
    std::int64_t stamp_ns = 0;
    std::array<double, 9> pose{};  // end effector after the step: xyz, rot6d
    double gripper = 0.0;
    std::array<double, 4> action{};  // commanded displacement xyz (m) and gripper command
    std::vector<float> embedding;
    // The low-dimensional scene after the step as a state-based policy reads
    // it (the simulation's policy features; robomimic's "object" observation);
    // empty on a real robot. Post-training the simulated policy needs it.
    std::vector<double> scene_features;
    ImageRef side;  // set by the writer
    ImageRef wrist;
};

class EpisodeWriter {
public:
    // Creates <root>/<robot_id>/episode_<n>/ and writes the header line.
    static Result<EpisodeWriter> create(const std::string& root, const std::string& robot_id, std::uint32_t episode,
                                        const nlohmann::json& header);
    EpisodeWriter(EpisodeWriter&& other) noexcept;
    EpisodeWriter& operator=(EpisodeWriter&& other) noexcept;
    EpisodeWriter(const EpisodeWriter&) = delete;
    EpisodeWriter& operator=(const EpisodeWriter&) = delete;
    ~EpisodeWriter();

    // Images first, then the line that refers to them. Step 0 (before the
    // first action, no embedding) is the episode's "start" line. A failed
    // write (a full disk) cuts all three files back to the step before, so
    // the store stays whole and a later step may still be appended; the
    // files are synced to disk at least once a second.
    Result<void> append_step(StepRecord step, const std::vector<std::uint8_t>& side_jpeg,
                             const std::vector<std::uint8_t>& wrist_jpeg);
    // {"kind": ..., ...}: alert, rewind, takeover_start, takeover_end, hand_back, verdict, ...
    // Synced to disk before it returns.
    Result<void> append_event(const nlohmann::json& event);
    // A line that comes with every step (a policy process's embedding):
    // synced with the steps, at least once a second, not on its own.
    Result<void> append_step_line(const nlohmann::json& line);
    // The files synced, then episode.json written durably.
    Result<void> finish(const nlohmann::json& summary);

    const std::string& directory() const { return directory_; }

private:
    EpisodeWriter() = default;
    Result<void> append_line(const nlohmann::json& line);
    Result<void> append_whole_line(const nlohmann::json& line);  // cut back when it fails
    Result<void> sync();
    Result<void> sync_if_due();  // once a second at most
    void close_all();

    std::string directory_;
    int steps_fd_ = -1;
    int side_fd_ = -1;
    int wrist_fd_ = -1;
    std::uint64_t steps_size_ = 0;
    std::uint64_t side_size_ = 0;
    std::uint64_t wrist_size_ = 0;
    std::chrono::steady_clock::time_point last_sync_;
};

struct EpisodeLog {
    std::string directory;
    nlohmann::json header;
    std::optional<StepRecord> start;        // step 0: the scene before the first action
    std::vector<StepRecord> steps;          // the episode as it stands: rewound steps removed
    std::vector<StepRecord> rewound;        // steps a rewind took out, in the order they were taken
    std::vector<nlohmann::json> events;     // every line after the header but steps and embeddings, in order
    std::optional<nlohmann::json> summary;  // episode.json; none when the node stopped mid-episode
    bool torn_tail = false;                 // the last line was cut off (the node was killed writing it)
};

// Writes episode.json durably (temporary file synced, then renamed): at the end
// of an episode, and again when a reviewer's verdict comes for it later.
Result<void> write_episode_summary(const std::string& directory, const nlohmann::json& summary);

// Reads an episode folder; a malformed line other than a torn last one is an
// error naming the file and line.
Result<EpisodeLog> read_episode(const std::string& directory);
Result<std::vector<std::uint8_t>> read_image(const std::string& directory, const std::string& camera,
                                             const ImageRef& ref);
// Episode folders of a robot, in episode order.
std::vector<std::string> list_episodes(const std::string& root, const std::string& robot_id);
// Every robot's episode folders under a store root, by robot id then episode;
// an Error when root is not a folder.
Result<std::vector<std::string>> list_store_episodes(const std::string& root);
// The number after the highest stored episode (0 when none): a restarted node never reuses one.
std::uint32_t next_episode_number(const std::string& root, const std::string& robot_id);

// A robot's episode counter, kept apart from the store (systemd's state
// folder) so that a robot restarted without its store, wiped or never
// configured, does not number from 0 again: the file holds the next number.
// A missing file reads as 0; anything but a number is an Error naming it.
Result<std::uint32_t> read_episode_counter(const std::string& path);
// Written durably before the episode it counts starts.
Result<void> write_episode_counter(const std::string& path, std::uint32_t next);

}  // namespace armada::episode_store
