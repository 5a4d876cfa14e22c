#pragma once

// What Foxglove (and other viewers that know its well-known types) shows
// without armada's types: every camera frame of an Observation as a
// foxglove.CompressedImage and the end-effector pose as a
// foxglove.PoseInFrame, JSON Schema with json messages
// (https://docs.foxglove.dev/docs/sdk/schemas), on channels of their own per
// robot: armada/<robot>/side_cam, armada/<robot>/wrist_cam, armada/<robot>/ee_pose.
// The raw armada/observation channel is written as before; these are beside it.

#include <array>
#include <cstdint>
#include <map>
#include <string>

#include <armada/msg/perception.h>

#include "armada/common/result.hpp"
#include "armada/mcap/mcap.hpp"

namespace armada::record {

inline constexpr const char* compressed_image_schema_name = "foxglove.CompressedImage";
inline constexpr const char* pose_in_frame_schema_name = "foxglove.PoseInFrame";

// The messages, as Foxglove's JSON schemas define them.
std::string compressed_image_json(std::int64_t stamp_ns, const std::string& frame_id,
                                  const msg::CompressedImage& image);
std::string pose_in_frame_json(std::int64_t stamp_ns, const std::string& frame_id, const msg::EePose& pose);

// Sequence numbers per robot and view, kept across the files a recorder
// rotates through (as the raw channels' are).
using ViewSequences = std::map<std::string, std::array<std::uint32_t, 3>>;

// The view channels of one open file: created on a robot's first
// observation, at most max_robots robots (forged robot ids cannot grow a
// file's channel list without bound). A robot id that cannot be part of a
// topic name (not UTF-8, a control character or '/') gets no views.
class FoxgloveViews {
public:
    static constexpr std::size_t max_robots = 256;

    FoxgloveViews(mcap::Writer& file, ViewSequences& sequences) : file_(file), sequences_(sequences) {}

    struct Written {
        std::uint64_t bytes = 0;
        std::map<std::string, std::uint64_t> messages;  // per view channel
        bool skipped = false;                           // no views for this observation: its robot id, or the robot cap
    };
    // The observation's frames and pose at the raw message's log time, into
    // `written` as they go (an error leaves what was written before it).
    // A pose with a value that is not finite is left out.
    Result<void> write(const msg::Observation& observation, std::uint64_t log_time, Written& written);

private:
    static constexpr std::array<const char*, 3> view_names{"side_cam", "wrist_cam", "ee_pose"};
    static constexpr std::size_t side_cam = 0, pose = 2;
    struct RobotChannels {
        std::array<std::string, 3> topics;  // by view_names
        std::array<std::uint16_t, 3> ids{};
    };
    // None: the robot gets no views.
    Result<RobotChannels*> channels_of(const std::string& robot_id);

    mcap::Writer& file_;
    ViewSequences& sequences_;
    std::uint16_t image_schema_ = 0, pose_schema_ = 0;  // 0: not added yet
    std::map<std::string, RobotChannels> robots_;
    bool warned_full_ = false;
};

}  // namespace armada::record
