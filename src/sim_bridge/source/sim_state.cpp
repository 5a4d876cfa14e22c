#include "armada/sim_bridge/sim_state.hpp"

#include <algorithm>
#include <cmath>

namespace armada::sim_bridge {

msg::SimState describe_scene(const sim::SceneState& scene) {
    msg::SimState s;
    s.step(static_cast<std::uint32_t>(scene.step));
    s.task(static_cast<std::uint16_t>(scene.task));
    s.ee({scene.ee.x(), scene.ee.y(), scene.ee.z()});
    s.ee_yaw(scene.ee_yaw);
    s.gripper(scene.gripper);
    s.held(scene.held);
    const std::size_t count = std::min(scene.objects.size(), s.objects().size());
    s.object_count(static_cast<std::uint16_t>(count));
    for (std::size_t k = 0; k < count; ++k) {
        const auto& from = scene.objects[k];
        auto& to = s.objects()[k];
        to.kind(static_cast<std::uint16_t>(from.kind));
        to.position({from.position.x(), from.position.y(), from.position.z()});
        to.yaw(from.yaw);
        to.size({from.size.x(), from.size.y(), from.size.z()});
        to.upright(from.upright);
    }
    s.failure_step(scene.failure_step);
    s.failure(sim::failure_mode_name(scene.failure));
    return s;
}

bool scene_is_complete(const msg::SimState& state) {
    if (state.object_count() < 2 || state.object_count() > state.objects().size()) return false;
    const auto finite = [](const auto& values) {
        return std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
    };
    if (!finite(state.ee()) || !std::isfinite(state.gripper())) return false;
    for (std::size_t k = 0; k < state.object_count(); ++k) {
        if (!finite(state.objects()[k].position()) || !finite(state.objects()[k].size())) return false;
    }
    return true;
}

sim::SceneState scene_from(const msg::SimState& state) {
    sim::SceneState scene;
    scene.task = state.task() <= static_cast<std::uint16_t>(sim::Task::drawer) ? static_cast<sim::Task>(state.task())
                                                                               : sim::Task::pick_place;
    scene.step = static_cast<int>(state.step());
    scene.ee = sim::Vec3(state.ee()[0], state.ee()[1], state.ee()[2]);
    scene.ee_yaw = state.ee_yaw();
    scene.gripper = state.gripper();
    scene.held = state.held();
    const std::size_t count = std::min<std::size_t>(state.object_count(), state.objects().size());
    for (std::size_t k = 0; k < count; ++k) {
        const auto& from = state.objects()[k];
        sim::Object object;
        object.kind =
            static_cast<sim::ObjectKind>(std::min(from.kind(), static_cast<std::uint16_t>(sim::ObjectKind::cabinet)));
        object.position = sim::Vec3(from.position()[0], from.position()[1], from.position()[2]);
        object.yaw = from.yaw();
        object.size = sim::Vec3(from.size()[0], from.size()[1], from.size()[2]);
        object.upright = from.upright();
        scene.objects.push_back(object);
    }
    return scene;
}

}  // namespace armada::sim_bridge
