#pragma once

// The tabletop on MuJoCo: config/scenes/tabletop.xml (arm, gripper, table,
// cameras) with one episode's objects added, compiled once per episode; an
// mjData that copies exactly (a snapshot is its state vector); and the arm
// driven by end-effector targets through damped least-squares IK on
// position servos, with gravity compensated at every physics step.

#include <mujoco/mujoco.h>

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "armada/common/result.hpp"
#include "armada/sim/world.hpp"

namespace armada::sim::mujoco {

constexpr int arm_joints = 6;
using ArmVector = Eigen::Matrix<double, arm_joints, 1>;

// What the episode puts on the table, in the world's terms (centre, yaw,
// full size), with the physical properties drawn for this episode.
struct BodySpec {
    Object object;
    double mass = 0.1;            // kg
    double friction = 1.0;        // sliding
    double slide_friction = 0.3;  // drawer: its slide's dry friction (N); a jammed one holds against the arm
};

// One of the scene's textures as this episode draws it: MuJoCo's builtin
// pattern, its two colours, scattered specks, and how often it repeats.
struct SurfaceLook {
    std::string pattern = "checker";                // checker, gradient or flat
    std::array<double, 3> color1{0.3, 0.42, 0.55};  // BGR, as Object::color
    std::array<double, 3> color2{0.27, 0.38, 0.5};
    double speckle = 0.0;  // share of texels marked with a third colour
    std::array<double, 3> speckle_color{0.2, 0.2, 0.2};
    int repeat = 6;  // tiles across the surface
};

struct EpisodeScene {
    std::vector<BodySpec> bodies;  // [0] the manipulated object, [1] the target, then distractors
    SurfaceLook table;             // the scene's table_texture and table material
    SurfaceLook floor{"flat", {0.32, 0.3, 0.3}, {0.32, 0.3, 0.3}, 0.0, {0.2, 0.2, 0.2}, 1};
};

// The compiled model and the indices armada needs into it.
class PhysicsModel {
public:
    static Result<std::shared_ptr<const PhysicsModel>> build(const EpisodeScene& scene,
                                                             const std::filesystem::path& scene_file);
    // What it was built from (a scene reset rebuilds it with the drawer freed).
    const EpisodeScene& scene() const { return scene_; }
    const std::filesystem::path& scene_file() const { return scene_file_; }

    const mjModel* model() const { return model_.get(); }
    int tcp_site() const { return tcp_site_; }
    int arm_qpos(int k) const { return arm_qpos_[static_cast<std::size_t>(k)]; }
    int arm_dof(int k) const { return arm_dof_[static_cast<std::size_t>(k)]; }
    double arm_lower(int k) const { return arm_lower_[static_cast<std::size_t>(k)]; }
    double arm_upper(int k) const { return arm_upper_[static_cast<std::size_t>(k)]; }
    int arm_actuator(int k) const { return arm_actuator_[static_cast<std::size_t>(k)]; }
    int arm_rate_actuator(int k) const { return arm_rate_actuator_[static_cast<std::size_t>(k)]; }
    // The two fingers' servos (a target opening each, metres).
    const std::array<int, 2>& finger_actuators() const { return finger_actuators_; }
    double gripper_open() const { return gripper_open_; }
    int left_pad() const { return left_pad_; }
    int right_pad() const { return right_pad_; }
    int side_camera() const { return side_camera_; }
    // Whether a body is part of the arm (its base down to the fingers), and whether one of its fingers.
    bool arm_body(int body) const { return arm_body_[static_cast<std::size_t>(body)] != 0; }
    bool finger_body(int body) const { return body == left_finger_body_ || body == right_finger_body_; }
    int table_geom() const { return table_geom_; }
    int wrist_camera() const { return wrist_camera_; }
    // The body and its first geom for each EpisodeScene body, in order.
    int object_body(std::size_t k) const { return object_body_[k]; }
    std::size_t objects() const { return object_body_.size(); }
    // The free joint's qpos address (-1: fixed to the table).
    int object_qpos(std::size_t k) const { return object_qpos_[k]; }
    // Length of a state vector (time, qpos, qvel, act, ctrl, warm start).
    int state_size() const;

private:
    struct Deleter {
        void operator()(mjModel* m) const { mj_deleteModel(m); }
    };
    std::unique_ptr<mjModel, Deleter> model_;
    EpisodeScene scene_;
    std::filesystem::path scene_file_;
    int tcp_site_ = -1;
    std::array<int, arm_joints> arm_qpos_{};
    std::array<int, arm_joints> arm_dof_{};
    std::array<double, arm_joints> arm_lower_{};
    std::array<double, arm_joints> arm_upper_{};
    std::array<int, arm_joints> arm_actuator_{};
    std::array<int, arm_joints> arm_rate_actuator_{};
    std::array<int, 2> finger_actuators_{-1, -1};
    double gripper_open_ = 0.0;
    int left_pad_ = -1;
    int right_pad_ = -1;
    int side_camera_ = -1;
    int wrist_camera_ = -1;
    std::vector<int> object_body_;
    std::vector<int> object_qpos_;
    std::vector<char> arm_body_;  // per body
    int left_finger_body_ = -1;
    int right_finger_body_ = -1;
    int table_geom_ = -1;
};

// The MJCF of one episode's objects (what replaces the scene's marker).
std::string objects_mjcf(const EpisodeScene& scene);

// An mjData for a model, copyable.
class PhysicsData {
public:
    explicit PhysicsData(std::shared_ptr<const PhysicsModel> model);
    PhysicsData(const PhysicsData& other);
    PhysicsData& operator=(const PhysicsData& other);
    PhysicsData(PhysicsData&&) noexcept = default;
    PhysicsData& operator=(PhysicsData&&) noexcept = default;
    ~PhysicsData() = default;

    const PhysicsModel& physics() const { return *model_; }
    const std::shared_ptr<const PhysicsModel>& shared_model() const { return model_; }
    const mjModel* model() const { return model_->model(); }
    mjData* data() { return data_.get(); }
    const mjData* data() const { return data_.get(); }

    // Everything the next step depends on; restore() then continues bit for bit.
    std::vector<double> state() const;
    void restore(const std::vector<double>& state);

private:
    struct Deleter {
        void operator()(mjData* d) const { mj_deleteData(d); }
    };
    std::shared_ptr<const PhysicsModel> model_;
    std::unique_ptr<mjData, Deleter> data_;
};

// The tool frame armada commands: the TCP between the fingertips, the
// gripper pointing down, turned by yaw about the vertical.
Eigen::Matrix3d tool_orientation(double yaw);

struct IkResult {
    ArmVector joints;
    double position_error = 0.0;     // metres
    double orientation_error = 0.0;  // radians (approximately)
};

// Joint angles that put the TCP at `target` with tool_orientation(yaw),
// starting from `seed`; `scratch` is overwritten (its qpos holds the result).
IkResult solve_ik(PhysicsData& scratch, const ArmVector& seed, const Vec3& target, double yaw);

// Advances `seconds` of physics with the arm's servos moving linearly from
// `from` to `to` joint targets and the gripper servo at `gripper_target`
// (finger opening, metres); gravity on the arm is compensated.
void advance(PhysicsData& physics, const ArmVector& from, const ArmVector& to, double gripper_target, double seconds);

// Where things are now, read from the simulation.
Vec3 tcp_position(const PhysicsData& physics);
ArmVector arm_joints_now(const PhysicsData& physics);

// True when both finger pads touch the object's geoms.
bool pinched(const PhysicsData& physics, std::size_t object);

// The hardest normal force (N) with which the arm, or what it holds
// (`held`, -1: nothing), presses on `obstacles` (EpisodeScene indices) or,
// for the arm above its fingers, on the table.
double collision_force(const PhysicsData& physics, const std::vector<std::size_t>& obstacles, int held);

}  // namespace armada::sim::mujoco
