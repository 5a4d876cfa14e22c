// The Foxglove views' messages as Foxglove reads them: JSON whose fields are
// the published schemas', image bytes in base64, and a pose whose quaternion
// turns the end-effector's axes where its rot6d says they point.

#include <catch2/catch.hpp>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "armada/record/foxglove_views.hpp"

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

    // Columns a little off orthonormal (rounded on the wire) still give a rotation; degenerate ones the identity.
    pose.rot6d({2, 0, 0, 0.01, 1, 0});
    const auto skewed = nlohmann::json::parse(armada::record::pose_in_frame_json(0, "f", pose));
    CHECK(skewed["pose"]["orientation"]["w"].get<double>() == Approx(1.0));
    pose.rot6d({0, 0, 0, 0, 0, 0});
    const auto zero = nlohmann::json::parse(armada::record::pose_in_frame_json(0, "f", pose));
    CHECK(zero["pose"]["orientation"]["w"].get<double>() == Approx(1.0));
}
