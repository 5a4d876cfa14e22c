#include "armada/operator_app/recovery.hpp"

#include "armada/sim_bridge/sim_state.hpp"

namespace armada::operator_app {

RecoveryTarget recovery_target(sim::ScriptedExpert& controller, const msg::SimState& scene,
                               const Eigen::Vector3d& takeover_pose) {
    const sim::SceneState state = sim_bridge::scene_from(scene);
    const sim::Action action = controller.act(state);
    return {state.ee + action.delta - takeover_pose, action.gripper};
}

}  // namespace armada::operator_app
