#pragma once

// A tabletop world for FLOAT to watch: an end effector pointing down (position
// and yaw; rot6d in the samples), a parallel gripper, and rigid objects. Two
// engines behind one interface:
// - mujoco (the default): a 6-joint arm in MuJoCo (config/scenes/tabletop.xml) driven by
//   end-effector targets through IK; contact, grasping, slipping and
//   toppling are the physics engine's; cameras rendered by MuJoCo.
// - planar: the original rule-based world (a grasped object moves with the
//   gripper, a tall block hit low and fast topples), drawn with OpenCV;
//   cheap, for tests of what does not depend on physics.
// One step is one control period (0.1 s). Deterministic under its seed;
// snapshot() and restore() put the scene back exactly as it was (the scene
// reset a human does after a rewind).

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/sim/engine.hpp"
#include "armada/sim/failure_mix.hpp"

namespace armada::sim {

using Vec3 = Eigen::Vector3d;

// drawer: pull a drawer open by its handle (the articulated task; mujoco engine only).
enum class Task { pick_place, push, drawer };

const std::vector<std::string>& task_names();
Result<Task> parse_task(const std::string& name);
std::string task_name(Task task);

Result<Engine> parse_engine(const std::string& name);
std::string engine_name(Engine engine);

namespace mujoco {
class PhysicsModel;
class PhysicsData;
}  // namespace mujoco

// drawer: the drawer's handle (where it is as the drawer slides); cabinet:
// where that handle rests when the drawer is closed.
enum class ObjectKind { cube, puck, bin, goal, distractor, drawer, cabinet };

struct Object {
    ObjectKind kind = ObjectKind::cube;
    Vec3 position = Vec3::Zero();  // centre; z = half height when resting
    double yaw = 0.0;
    Vec3 size = Vec3(0.04, 0.04, 0.04);
    std::array<double, 3> color{0.8, 0.2, 0.2};  // BGR in [0, 1]
    bool upright = true;                         // false: knocked over (unrecoverable)
};

// The failure mix of the demo and the experiments (docs/sim.md): slip 0.1,
// knock-over, stall, wrong target, lighting change and (the drawer task) a
// stuck drawer 0.05 each, one distractor.
FailureOptions standard_failure_mix();

// The options as `armada sim rollouts` takes them (--slip-rate 0.1 ...), for child processes.
std::vector<std::string> failure_flags(const FailureOptions& failures);

// What the controller commands for one step.
struct Action {
    Vec3 delta = Vec3::Zero();  // end-effector displacement, metres (clipped to the speed limit)
    double gripper = 0.0;       // 0 open, 1 closed
};

struct Lighting {
    double brightness = 1.0;
    std::array<double, 3> tint{1.0, 1.0, 1.0};
};

// The MuJoCo engine's part of a scene (empty on the planar world).
struct PhysicsState {
    std::shared_ptr<const mujoco::PhysicsModel> model;  // this episode's compiled scene
    std::vector<double> state;                          // time, qpos, qvel, act, ctrl, solver warm start
    std::array<double, 6> joint_targets{};              // the arm servos' last targets
};

// Everything that makes the scene what it is; copyable, so a snapshot is a copy.
struct SceneState {
    Engine engine = Engine::planar;  // a scene without MuJoCo's state can only be drawn by the planar world
    Task task = Task::pick_place;
    int step = 0;
    Vec3 ee = Vec3(0.0, -0.2, 0.3);
    double ee_yaw = 0.0;
    double gripper = 0.0;  // actual opening state, follows the command
    int held = -1;         // index of the grasped object
    // mujoco: the object the gripper closed on and was told to keep holding
    // (losing it is a slip, opening away from the target a drop).
    int gripped = -1;
    std::vector<Object> objects;  // [0] the manipulated object, [1] the target (bin, goal, cabinet)
    Lighting lighting;
    std::uint32_t texture_seed = 0;
    // Injected failure of this episode and when it strikes (steps).
    FailureMode planned_failure = FailureMode::none;
    int failure_trigger_step = -1;
    int failure_step = -1;  // ground truth: when the episode became a failure
    FailureMode failure = FailureMode::none;
    std::mt19937 rng;
    PhysicsState physics;
};

class World {
public:
    static constexpr double dt = 0.1;          // seconds per step
    static constexpr double max_speed = 0.25;  // m/s of the end effector
    static constexpr double table_half_extent = 0.5;

    // The mujoco engine compiles the episode's scene here: a missing or
    // broken scene file throws std::runtime_error naming it, as does the
    // drawer task on the planar engine.
    World(Task task, std::uint32_t seed, const FailureOptions& failures = {}, Engine engine = Engine::mujoco);

    // An error inside MuJoCo throws std::runtime_error ("MuJoCo: ..."), the
    // world left as it was before the step.
    void step(const Action& action);
    bool success() const;
    // A failure that no controller can undo without a scene reset (an object knocked over).
    bool unrecoverable() const;

    const SceneState& state() const { return state_; }
    SceneState snapshot() const { return state_; }
    void restore(const SceneState& snapshot) { state_ = snapshot; }

    // How far the drawer is open (m); 0 for the other tasks.
    double drawer_opening() const;
    // The drawer counts as open from here.
    static constexpr double drawer_open = 0.12;

    // Marks the episode failed at the current step with the given mode (first call wins).
    void mark_failure(FailureMode mode);

    // A person's scene reset: the scene as `snapshot` holds it, with the
    // injected failure undone (a jammed drawer freed). MuJoCo's rebuild of
    // the scene can throw std::runtime_error naming the scene file.
    void reset_scene(const SceneState& snapshot);

private:
    void place_objects(std::mt19937& rng);
    void update_grasp(double command);
    void push_objects(const Vec3& from, const Vec3& to);
    void maybe_inject();
    void change_lighting_when_due();
    void build_physics(std::uint32_t seed);
    void step_physics(const Vec3& to, double gripper_command);
    void free_jammed_drawer();
    void observe_failures(const mujoco::PhysicsData& physics, const Vec3& target, double gripper_command,
                          const Vec3& item_before);

    SceneState state_;
    FailureOptions failures_;
};

// The end-effector orientation as rot6d (first two rotation-matrix columns):
// gripper pointing down, rotated by yaw about the vertical.
std::array<double, 6> rot6d_from_yaw(double yaw);

}  // namespace armada::sim
