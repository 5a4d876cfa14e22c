#include "armada/record/foxglove_views.hpp"

#include <fmt/format.h>
#include <openssl/evp.h>
#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace armada::record {

namespace {

// Foxglove's published JSON schemas, field for field.
constexpr const char* time_schema =
    R"({"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},)"
    R"("nsec":{"type":"integer","minimum":0,"maximum":999999999}}})";

std::string compressed_image_schema() {
    return fmt::format(
        R"({{"title":"foxglove.CompressedImage","description":"A compressed image","type":"object","properties":{{)"
        R"("timestamp":{},"frame_id":{{"type":"string"}},)"
        R"("data":{{"type":"string","contentEncoding":"base64"}},"format":{{"type":"string"}}}}}})",
        time_schema);
}

std::string pose_in_frame_schema() {
    return fmt::format(
        R"({{"title":"foxglove.PoseInFrame","description":"A timestamped pose in 3D space","type":"object",)"
        R"("properties":{{"timestamp":{},"frame_id":{{"type":"string"}},"pose":{{"title":"foxglove.Pose",)"
        R"("type":"object","properties":{{"position":{{"title":"foxglove.Vector3","type":"object","properties":{{)"
        R"("x":{{"type":"number"}},"y":{{"type":"number"}},"z":{{"type":"number"}}}}}},)"
        R"("orientation":{{"title":"foxglove.Quaternion","type":"object","properties":{{"x":{{"type":"number"}},)"
        R"("y":{{"type":"number"}},"z":{{"type":"number"}},"w":{{"type":"number"}}}}}}}}}}}}}})",
        time_schema);
}

// Robot ids are bytes off the wire: invalid UTF-8 is replaced, not thrown on.
std::string dump(const nlohmann::json& j) {
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

nlohmann::json timestamp(std::int64_t stamp_ns) {
    const std::int64_t ns = std::max<std::int64_t>(stamp_ns, 0);
    return {{"sec", ns / 1'000'000'000}, {"nsec", ns % 1'000'000'000}};
}

std::string base64(const std::uint8_t* data, std::size_t size) {
    std::string out(4 * ((size + 2) / 3), '\0');
    const int written = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()), data, static_cast<int>(size));
    out.resize(static_cast<std::size_t>(std::max(written, 0)));
    return out;
}

// Valid UTF-8 without control characters or '/': a robot id that can stand in a topic name.
bool topic_safe(const std::string& id) {
    if (id.empty()) return false;
    for (std::size_t i = 0; i < id.size();) {
        const auto c = static_cast<unsigned char>(id[i]);
        if (c < 0x20 || c == 0x7f || c == '/') return false;
        // The continuation bytes this lead byte announces.
        const int extra = c < 0x80 ? 0 : (c >> 5) == 0x6 ? 1 : (c >> 4) == 0xe ? 2 : (c >> 3) == 0x1e ? 3 : -1;
        if (extra < 0) return false;
        const std::size_t end = i + 1 + static_cast<std::size_t>(extra);
        if (end > id.size()) return false;
        for (std::size_t k = i + 1; k < end; ++k) {
            if ((static_cast<unsigned char>(id[k]) >> 6) != 0x2) return false;
        }
        i = end;
    }
    return true;
}

bool finite(const msg::EePose& pose) {
    const auto ok = [](const auto& values) {
        return std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
    };
    return ok(pose.position()) && ok(pose.rot6d());
}

// rot6d holds the rotation's first two columns; Gram-Schmidt makes them orthonormal whatever their rounding.
Eigen::Quaterniond orientation(const msg::EePose& pose) {
    const auto& r = pose.rot6d();
    const Eigen::Vector3d first(r[0], r[1], r[2]);
    const Eigen::Vector3d second(r[3], r[4], r[5]);
    if (first.norm() < 1e-9) return Eigen::Quaterniond::Identity();
    const Eigen::Vector3d x = first.normalized();
    const Eigen::Vector3d y_raw = second - x.dot(second) * x;
    if (y_raw.norm() < 1e-9) return Eigen::Quaterniond::Identity();
    const Eigen::Vector3d y = y_raw.normalized();
    Eigen::Matrix3d rotation;
    rotation << x, y, x.cross(y);
    return Eigen::Quaterniond(rotation).normalized();
}

}  // namespace

std::string compressed_image_json(std::int64_t stamp_ns, const std::string& frame_id,
                                  const msg::CompressedImage& image) {
    // Written out rather than dumped: the base64 needs no escaping, and scanning a frame's worth of it
    // for characters to escape cost the recorder more than the encoding itself.
    std::string out = fmt::format(R"({{"timestamp":{},"frame_id":{},"format":{},"data":")", dump(timestamp(stamp_ns)),
                                  dump(frame_id), dump(image.format().to_string()));
    out += base64(image.data().data(), image.data().size());
    out += "\"}";
    return out;
}

std::string pose_in_frame_json(std::int64_t stamp_ns, const std::string& frame_id, const msg::EePose& pose) {
    const auto& p = pose.position();
    const auto q = orientation(pose);
    return dump({{"timestamp", timestamp(stamp_ns)},
                 {"frame_id", frame_id},
                 {"pose",
                  {{"position", {{"x", p[0]}, {"y", p[1]}, {"z", p[2]}}},
                   {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}}}});
}

Result<FoxgloveViews::RobotChannels*> FoxgloveViews::channels_of(const std::string& robot_id) {
    if (const auto found = robots_.find(robot_id); found != robots_.end()) return &found->second;
    if (!topic_safe(robot_id)) return static_cast<RobotChannels*>(nullptr);
    if (robots_.size() >= max_robots) {
        if (!warned_full_) {
            spdlog::warn("foxglove views: {} robots in this file already; robot '{}' and later ones get none",
                         max_robots, robot_id);
            warned_full_ = true;
        }
        return static_cast<RobotChannels*>(nullptr);
    }
    if (image_schema_ == 0) {
        auto image = file_.add_schema(compressed_image_schema_name, "jsonschema", compressed_image_schema());
        auto pose_schema = image ? file_.add_schema(pose_in_frame_schema_name, "jsonschema", pose_in_frame_schema())
                                 : Result<std::uint16_t>(image.error());
        if (!pose_schema) return pose_schema.error();
        image_schema_ = image.value();
        pose_schema_ = pose_schema.value();
    }
    RobotChannels channels;
    for (std::size_t i = 0; i < view_names.size(); ++i) {
        channels.topics[i] = fmt::format("armada/{}/{}", robot_id, view_names[i]);
        auto channel = file_.add_channel(channels.topics[i], i == pose ? pose_schema_ : image_schema_, "json");
        if (!channel) return channel.error();
        channels.ids[i] = channel.value();
    }
    return &robots_.emplace(robot_id, channels).first->second;
}

Result<void> FoxgloveViews::write(const msg::Observation& observation, std::uint64_t log_time, Written& written) {
    const std::string robot = observation.robot_id().to_string();
    auto found = channels_of(robot);
    if (!found) return found.error();
    RobotChannels* channels = found.value();
    if (channels == nullptr) {
        written.skipped = true;
        return success();
    }
    auto& sequence = sequences_[robot];
    const auto stamp = static_cast<std::uint64_t>(std::max<std::int64_t>(observation.stamp_ns(), 0));
    for (std::size_t i = 0; i < view_names.size(); ++i) {
        const msg::CompressedImage& image = i == side_cam ? observation.side_cam() : observation.wrist_cam();
        if (i != pose && image.data().empty()) continue;            // a camera the robot does not have
        if (i == pose && !finite(observation.ee_pose())) continue;  // JSON has no NaN
        const std::string frame = robot + "/" + (i == pose ? "base" : view_names[i]);
        const std::string json = i == pose ? pose_in_frame_json(observation.stamp_ns(), frame, observation.ee_pose())
                                           : compressed_image_json(observation.stamp_ns(), frame, image);
        auto done = file_.write(channels->ids[i], ++sequence[i], log_time, stamp,
                                reinterpret_cast<const std::uint8_t*>(json.data()), json.size());
        if (!done) return done.error();
        written.bytes += json.size();
        ++written.messages[channels->topics[i]];
    }
    return success();
}

}  // namespace armada::record
