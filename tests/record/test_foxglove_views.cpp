// The Foxglove views' messages as Foxglove reads them: JSON whose fields are
// the published schemas', image bytes in base64, and a pose whose quaternion
// turns the end-effector's axes where its rot6d says they point; and their
// channels in MCAP files: sequences per channel across files, ids that no
// topic can hold and robots past the cap left without views.

#include <catch2/catch.hpp>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "armada/mcap/mcap.hpp"
#include "armada/record/foxglove_views.hpp"
#include "process.hpp"

namespace msg = armada::msg;

TEST_CASE("a camera frame becomes a foxglove.CompressedImage: base64 bytes, its format and the frame's time") {
    msg::CompressedImage image;
    image.format("jpeg");
    image.data({'M', 'a', 'n', 0xff, 0xd8});
    const auto j = nlohmann::json::parse(
        armada::record::compressed_image_json(1'765'000'000'123'456'789, "robot_1/side_cam", image));
    CHECK(j["data"] == "TWFu/9g=");
    CHECK(j["format"] == "jpeg");
    CHECK(j["frame_id"] == "robot_1/side_cam");
    CHECK(j["timestamp"] == nlohmann::json{{"sec", 1'765'000'000}, {"nsec", 123'456'789}});
}

TEST_CASE("an end-effector pose becomes a foxglove.PoseInFrame whose quaternion is the rot6d's rotation") {
    msg::EePose pose;
    pose.position({0.1, -0.2, 0.3});
    // Pointing down, turned a quarter round: x axis along +y, y axis along +x (z then points down).
    pose.rot6d({0, 1, 0, 1, 0, 0});
    const auto j = nlohmann::json::parse(armada::record::pose_in_frame_json(5, "robot_1/base", pose));
    CHECK(j["timestamp"] == nlohmann::json{{"sec", 0}, {"nsec", 5}});
    CHECK(j["pose"]["position"] == nlohmann::json{{"x", 0.1}, {"y", -0.2}, {"z", 0.3}});
    const auto& o = j["pose"]["orientation"];
    const Eigen::Quaterniond q(o["w"].get<double>(), o["x"].get<double>(), o["y"].get<double>(), o["z"].get<double>());
    CHECK(q.norm() == Approx(1.0));
    CHECK((q * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm() < 1e-9);
    CHECK((q * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitX()).norm() < 1e-9);
    CHECK((q * Eigen::Vector3d::UnitZ() + Eigen::Vector3d::UnitZ()).norm() < 1e-9);

    // Columns off orthonormal (rounded on the wire, or scaled) still give the rotation their first column and
    // plane say: x along +y, the second column leaning toward x but y along -x.
    pose.rot6d({0, 2, 0, -1, 0.3, 0});
    const auto skewed = nlohmann::json::parse(armada::record::pose_in_frame_json(0, "f", pose));
    const auto& s = skewed["pose"]["orientation"];
    const Eigen::Quaterniond turned(s["w"].get<double>(), s["x"].get<double>(), s["y"].get<double>(),
                                    s["z"].get<double>());
    CHECK((turned * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm() < 1e-9);
    CHECK((turned * Eigen::Vector3d::UnitY() + Eigen::Vector3d::UnitX()).norm() < 1e-9);
    // Degenerate columns: the identity.
    pose.rot6d({0, 0, 0, 0, 0, 0});
    const auto zero = nlohmann::json::parse(armada::record::pose_in_frame_json(0, "f", pose));
    CHECK(zero["pose"]["orientation"]["w"].get<double>() == Approx(1.0));
}

namespace {

msg::Observation observation(const std::string& robot, std::int64_t stamp_ns) {
    msg::Observation o;
    o.robot_id(robot);
    o.stamp_ns(stamp_ns);
    for (auto* image : {&o.side_cam(), &o.wrist_cam()}) {
        image->format("jpeg");
        image->data({0xff, 0xd8, 0xff, 0xd9});
    }
    o.ee_pose().rot6d({1, 0, 0, 0, 1, 0});
    return o;
}

struct Channel {
    std::string schema;
    std::vector<std::uint32_t> sequences;
};

// Per view channel of a file: its schema and its messages' sequence numbers.
std::map<std::string, Channel> views_in(const std::string& path) {
    auto contents = armada::mcap::read_file(path);
    REQUIRE(contents.ok());
    std::map<std::string, Channel> out;
    for (const auto& [id, channel] : contents->channels) {
        out[channel.topic].schema = contents->schemas.at(channel.schema_id).name;
    }
    for (const auto& m : contents->messages)
        out[contents->channels.at(m.channel_id).topic].sequences.push_back(m.sequence);
    return out;
}

}  // namespace

TEST_CASE("views count their sequence per channel across files, and skip ids no topic can hold") {
    const std::string dir = armada::test::scratch_dir("foxglove-views");
    armada::record::ViewSequences sequences;
    const auto write_file = [&](const std::string& name, const std::vector<msg::Observation>& observations) {
        auto file = armada::mcap::Writer::open(dir + "/" + name);
        REQUIRE(file.ok());
        armada::record::FoxgloveViews views(file.value(), sequences);
        std::vector<bool> skipped;
        for (const auto& o : observations) {
            armada::record::FoxgloveViews::Written written;
            REQUIRE(views.write(o, static_cast<std::uint64_t>(o.stamp_ns()), written).ok());
            skipped.push_back(written.skipped);
        }
        REQUIRE(file->close().ok());
        return skipped;
    };
    auto not_finite = observation("r1", 3);
    not_finite.ee_pose().position({std::nan(""), 0, 0});
    CHECK(write_file("a.mcap", {observation("r1", 1), observation("r1", 2), not_finite,
                                observation(std::string("r\xff\xfe"), 4), observation("r/2", 5)}) ==
          std::vector<bool>{false, false, false, true, true});
    const auto a = views_in(dir + "/a.mcap");
    REQUIRE(a.size() == 3);  // r1's three; none for the ids no topic can hold
    CHECK(a.at("armada/r1/side_cam").schema == "foxglove.CompressedImage");
    CHECK(a.at("armada/r1/side_cam").sequences == std::vector<std::uint32_t>{1, 2, 3});
    CHECK(a.at("armada/r1/ee_pose").schema == "foxglove.PoseInFrame");
    CHECK(a.at("armada/r1/ee_pose").sequences == std::vector<std::uint32_t>{1, 2});  // the NaN pose left out

    // The next file (a rotation) adds its schemas and channels again and goes on counting.
    CHECK(write_file("b.mcap", {observation("r1", 6)}) == std::vector<bool>{false});
    const auto b = views_in(dir + "/b.mcap");
    CHECK(b.at("armada/r1/wrist_cam").sequences == std::vector<std::uint32_t>{4});
    CHECK(b.at("armada/r1/ee_pose").sequences == std::vector<std::uint32_t>{3});

    // At most 256 robots per file get views.
    std::vector<msg::Observation> fleet;
    for (int r = 0; r <= 256; ++r) fleet.push_back(observation("robot_" + std::to_string(r), r));
    const auto skipped = write_file("c.mcap", fleet);
    CHECK(std::count(skipped.begin(), skipped.end(), true) == 1);
    CHECK(skipped.back());
    CHECK(views_in(dir + "/c.mcap").size() == 3 * 256);
}
