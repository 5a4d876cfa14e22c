// The console's parts without a window or DDS: the fleet model, the
// rendering (labels found the way the Xvfb test finds them), the devices.

#include <catch2/catch.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "armada/console/teleop_device.hpp"
#include "armada/operator_app/console_render.hpp"
#include "armada/operator_app/fleet_model.hpp"
#include "image_match.hpp"

namespace {

namespace msg = armada::msg;
namespace op = armada::operator_app;

msg::RobotState state(const std::string& robot, std::uint32_t episode, std::uint32_t step, msg::RobotMode mode) {
    msg::RobotState s;
    s.robot_id(robot);
    s.episode().task("pick_place");
    s.episode().episode(episode);
    s.step(step);
    s.mode(mode);
    return s;
}

msg::FloatIndex index(const std::string& robot, std::uint32_t episode, std::uint32_t step, double value) {
    msg::FloatIndex i;
    i.robot_id(robot);
    i.episode().episode(episode);
    i.step(step);
    i.index(value);
    i.has_threshold(true);
    i.threshold(0.2);
    return i;
}

bool shows(const cv::Mat& image, const std::string& text, double scale, const cv::Scalar& color,
           const cv::Scalar& background) {
    return armada::test::find_image(image, op::label_image(text, scale, color, background)).has_value();
}

}  // namespace

TEST_CASE("the fleet model keeps each robot's curve per episode, replaces rewound steps and follows the queue") {
    op::FleetModel model;
    model.on_state(state("r1", 3, 5, msg::MODE_POLICY));
    for (std::uint32_t t = 1; t <= 10; ++t) {
        model.on_index(index("r1", 3, t, 0.01 * t));
    }
    model.on_index(index("r1", 3, 6, 0.5));  // after a rewind to 5: step 6 again
    auto snapshot = model.snapshot();
    REQUIRE(snapshot.robots.size() == 1);
    REQUIRE(snapshot.robots[0].curve.size() == 6);
    CHECK(snapshot.robots[0].curve.back().index == 0.5);
    CHECK(*snapshot.robots[0].threshold == 0.2);
    model.on_index(index("r1", 4, 1, 0.02));  // the next episode starts a new curve
    CHECK(model.snapshot().robots[0].curve.size() == 1);

    msg::InterventionRequest later, earlier;
    later.robot_id("r2");
    later.enqueued_ns(200);
    earlier.robot_id("r3");
    earlier.enqueued_ns(100);
    model.on_request(later, true);
    model.on_request(earlier, true);
    snapshot = model.snapshot();
    REQUIRE(snapshot.queue.size() == 2);
    CHECK(snapshot.queue[0].robot_id == "r3");  // oldest first
    model.on_request(earlier, false);           // served: withdrawn
    CHECK(model.snapshot().queue.size() == 1);

    msg::Observation frame;
    frame.robot_id("r2");
    model.on_observation(frame);
    CHECK_FALSE(model.snapshot().session_view.has_value());  // not the session robot
    model.set_session_robot("r2");
    model.on_observation(frame);
    CHECK(model.snapshot().session_view.has_value());
}

TEST_CASE("the fleet view lists every robot with its mode, and the session view names its robot and keys") {
    op::FleetModel model;
    model.on_state(state("robot_7", 1, 12, msg::MODE_POLICY));
    model.on_state(state("robot_8", 2, 3, msg::MODE_HOLDING));
    op::ConsoleStatus status;
    status.operator_id = "op1";
    status.device = "keyboard";
    const cv::Mat fleet = op::render_console(model.snapshot(), status);
    CHECK(fleet.size() == op::console_size);
    CHECK(shows(fleet, "robot_7", op::row_text_scale, op::row_text_color, op::console_background));
    CHECK(shows(fleet, "robot_8", op::row_text_scale, op::row_text_color, op::console_background));
    CHECK(shows(fleet, "HOLDING", 0.55, {60, 60, 230}, op::console_background));
    CHECK_FALSE(shows(fleet, "robot_9", op::row_text_scale, op::row_text_color, op::console_background));

    msg::Assignment session;
    session.robot_id("robot_8");
    session.assignment_id("a-1");
    status.session = session;
    status.taking_over = true;
    const cv::Mat view = op::render_console(model.snapshot(), status);
    CHECK(shows(view, "robot_8", 1.0, op::row_text_color, {48, 48, 48}));
    CHECK(shows(view, "Enter  accept (save)", 0.5, op::row_text_color, {48, 48, 48}));
}

TEST_CASE("the session view blends only the reference of the rewind its robot stands at") {
    op::FleetModel model;
    model.set_session_robot("r1");
    msg::RewindReference older;
    older.robot_id("r1");
    older.episode().task("pick_place");
    older.episode().episode(3);
    older.segment(1);
    model.on_reference(older);
    auto now = state("r1", 3, 20, msg::MODE_SCENE_RESET);
    now.segment(2);  // a second rewind: its reference has not arrived yet
    model.on_state(now);
    CHECK_FALSE(model.snapshot().session_reference.has_value());
    auto current = older;
    current.segment(2);
    model.on_reference(current);
    REQUIRE(model.snapshot().session_reference.has_value());
    CHECK(model.snapshot().session_reference->segment() == 2);
    model.on_state(state("r1", 4, 1, msg::MODE_POLICY));  // the next episode
    CHECK_FALSE(model.snapshot().session_reference.has_value());
}

TEST_CASE("devices: the keyboard moves 1 cm a key and toggles clutch and gripper, an absent device is an error") {
    auto keyboard = armada::console::make_device(armada::config::Device::keyboard);
    REQUIRE(keyboard.ok());
    auto& device = *keyboard.value();
    for (int key : {'d', 'd', 'w', 'f', 'g', 'c'}) {
        device.on_key(key);
    }
    const auto sample = device.poll({});
    REQUIRE(sample.ok());
    CHECK(sample->position.isApprox(Eigen::Vector3d(0.02, 0.01, -0.01)));
    CHECK(sample->gripper == 1.0);
    CHECK_FALSE(sample->clutch);
    device.recentre();
    CHECK(device.poll({})->position.isZero());

    auto simulated = armada::console::make_device(armada::config::Device::simulated);
    REQUIRE(simulated.ok());
    const auto no_scene = simulated.value()->poll({});
    REQUIRE_FALSE(no_scene.ok());
    CHECK_THAT(no_scene.error().message, Catch::Contains("no sim_state"));

    if (!armada::console::device_available(armada::config::Device::force_dimension)) {
        const auto haptic = armada::console::make_device(armada::config::Device::force_dimension);
        REQUIRE_FALSE(haptic.ok());
        CHECK_THAT(haptic.error().message, Catch::Contains("no Force Dimension SDK"));
    }
}
