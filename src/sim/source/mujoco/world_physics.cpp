// World's mujoco engine: the episode's scene compiled from its objects, each
// step an IK target for the arm and 0.1 s of physics, and the world's view
// (end effector, object poses, the grasp) read back from the simulation.

#include <fmt/format.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "armada/common/config_dir.hpp"
#include "armada/sim/world.hpp"
#include "physics.hpp"

namespace armada::sim {

namespace {

using mujoco::ArmVector;
using mujoco::PhysicsData;
using mujoco::PhysicsModel;

// An object tilted further than this from upright has been knocked over.
constexpr double knocked_over_cos = 0.7071;  // 45 degrees
constexpr double held_gripper = 0.5;

// The mjData a thread steps a model in (and the IK's scratch copy): a World
// holds only its state vector, so copies of a World stay independent.
struct Workspace {
    PhysicsData physics;
    PhysicsData scratch;
};

Workspace& workspace_for(const std::shared_ptr<const PhysicsModel>& model) {
    thread_local std::vector<std::unique_ptr<Workspace>> cache;  // most recently used last
    // A model only the cache still holds (its two mjData) has no world left.
    std::erase_if(cache, [](const auto& w) { return w->physics.shared_model().use_count() <= 2; });
    const auto found =
        std::find_if(cache.begin(), cache.end(), [&](const auto& w) { return w->physics.shared_model() == model; });
    if (found != cache.end()) {
        std::rotate(found, found + 1, cache.end());
        return *cache.back();
    }
    if (cache.size() >= 8) {
        cache.erase(cache.begin());
    }
    cache.push_back(std::make_unique<Workspace>(Workspace{PhysicsData(model), PhysicsData(model)}));
    return *cache.back();
}

ArmVector to_vector(const std::array<double, 6>& values) {
    return Eigen::Map<const ArmVector>(values.data());
}

std::array<double, 6> to_array(const ArmVector& values) {
    std::array<double, 6> out{};
    Eigen::Map<ArmVector>(out.data()) = values;
    return out;
}

// Where the arm starts an episode from: a bent elbow over the table.
ArmVector home_seed() {
    ArmVector seed;
    seed << 0.0, 0.0, -2.0, -1.1, 0.0, 0.0;
    return seed;
}

// Reads the simulation into the world's view of the scene.
void read_back(const PhysicsData& physics, SceneState& state) {
    const PhysicsModel& model = physics.physics();
    const mjData* d = physics.data();
    state.ee = mujoco::tcp_position(physics);
    for (std::size_t k = 0; k < state.objects.size() && k < model.objects(); ++k) {
        Object& object = state.objects[k];
        if (model.object_qpos(k) < 0) {
            continue;  // fixed to the table
        }
        const int body = model.object_body(k);
        const double* p = d->xpos + 3 * body;
        const double* r = d->xmat + 9 * body;  // row-major: column 2 is (r[2], r[5], r[8])
        object.position = Vec3(p[0], p[1], p[2]);
        object.yaw = std::atan2(r[3], r[0]);
        object.upright = r[8] > knocked_over_cos && p[2] > -0.05;
    }
    state.held = -1;
    if (state.gripper >= held_gripper) {
        for (std::size_t k = 0; k < state.objects.size() && k < model.objects(); ++k) {
            const ObjectKind kind = state.objects[k].kind;
            if ((kind == ObjectKind::cube || kind == ObjectKind::distractor || kind == ObjectKind::puck ||
                 kind == ObjectKind::drawer) &&
                mujoco::pinched(physics, k)) {
                state.held = static_cast<int>(k);
                break;
            }
        }
    }
}

// Pushing is done with the fingers closed, as a pusher: open fingers would
// straddle the puck from behind.
double finger_opening(const PhysicsModel& model, const SceneState& state) {
    return state.task == Task::push ? 0.0 : model.gripper_open() * (1.0 - state.gripper);
}

}  // namespace

void World::build_physics(std::uint32_t seed) {
    // Physical properties come from their own generator, so the planar
    // world's sequence of draws (and every planar episode) stays as it was.
    std::mt19937 rng(seed ^ 0x6d756a6fU);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    mujoco::EpisodeScene scene;
    for (Object& object : state_.objects) {
        mujoco::BodySpec body;
        if (object.kind == ObjectKind::cube || object.kind == ObjectKind::puck ||
            object.kind == ObjectKind::distractor) {
            const double scale = 0.9 + 0.2 * unit(rng);
            object.size *= scale;
            object.position.z() = object.size.z() / 2.0;
            body.mass = object.kind == ObjectKind::puck ? 0.1 + 0.15 * unit(rng) : 0.05 + 0.2 * unit(rng);
            body.friction = 0.7 + 0.5 * unit(rng);
        }
        body.object = object;
        scene.bodies.push_back(body);
    }
    const double wood = 0.85 + 0.3 * unit(rng);
    scene.table_color = {0.3 * wood, 0.42 * wood, 0.55 * wood};
    scene.table_color2 = {0.27 * wood, 0.38 * wood, 0.5 * wood};
    const auto scene_file = config_file("scenes/tabletop.xml");
    auto model = PhysicsModel::build(scene, scene_file);
    if (!model) {
        throw std::runtime_error(model.error().message);
    }
    state_.physics.model = model.value();
    Workspace& work = workspace_for(state_.physics.model);
    const auto home = mujoco::solve_ik(work.scratch, home_seed(), state_.ee, 0.0);
    mjData* d = work.physics.data();
    const PhysicsModel& physics = *state_.physics.model;
    for (int k = 0; k < mujoco::arm_joints; ++k) {
        d->qpos[physics.arm_qpos(k)] = home.joints(k);
    }
    mj_forward(work.physics.model(), d);
    // Objects settle on the table with the arm held where it starts.
    mujoco::advance(work.physics, home.joints, home.joints, finger_opening(physics, state_), 0.2);
    state_.physics.joint_targets = to_array(home.joints);
    state_.physics.state = work.physics.state();
    read_back(work.physics, state_);
}

void World::step_physics(const Vec3& to, double gripper_command) {
    Workspace& work = workspace_for(state_.physics.model);
    work.physics.restore(state_.physics.state);
    const ArmVector from = to_vector(state_.physics.joint_targets);
    const auto ik = mujoco::solve_ik(work.scratch, from, to, 0.0);
    state_.gripper += std::clamp(gripper_command - state_.gripper, -0.5, 0.5);

    // An injected slip: the grip fails while the object is held.
    const bool slip_now = state_.planned_failure == FailureMode::slip && state_.step >= state_.failure_trigger_step &&
                          state_.held == 0 && state_.failure == FailureMode::none;
    if (slip_now) {
        state_.gripper = 0.0;
    }
    mujoco::advance(work.physics, from, ik.joints, finger_opening(*state_.physics.model, state_), dt);
    state_.physics.joint_targets = to_array(ik.joints);
    read_back(work.physics, state_);
    if (slip_now) {
        mark_failure(FailureMode::slip);
    }

    // An injected knock-over: a shove the arm gives the object as it passes
    // (the next step's physics carries it out).
    Vec3 away = state_.objects[0].position - state_.ee;
    away.z() = 0.0;
    if (state_.planned_failure == FailureMode::knock_over && state_.step >= state_.failure_trigger_step &&
        state_.failure == FailureMode::none && state_.held < 0 && away.norm() < 0.08) {
        const PhysicsModel& model = *state_.physics.model;
        mjData* d = work.physics.data();
        const int dof = model.model()->jnt_dofadr[model.model()->body_jntadr[model.object_body(0)]];
        away = away.norm() > 1e-3 ? Vec3(away.normalized()) : Vec3(1.0, 0.0, 0.0);
        const double speed = state_.task == Task::pick_place ? 0.8 : 2.5;  // a puck is shoved off the table
        d->qvel[dof] = speed * away.x();
        d->qvel[dof + 1] = speed * away.y();
        // It tips about the horizontal axis across the shove; a free joint's
        // angular velocity is in the body's frame: R^T (row-major xmat) times it.
        const Vec3 spin = 12.0 * Vec3(-away.y(), away.x(), 0.0);
        const double* r = d->xmat + 9 * model.object_body(0);
        for (int i = 0; i < 3; ++i) {
            d->qvel[dof + 3 + i] = r[i] * spin.x() + r[3 + i] * spin.y() + r[6 + i] * spin.z();
        }
        mark_failure(FailureMode::knock_over);
    }
    if (state_.planned_failure == FailureMode::lighting_change) {
        change_lighting_when_due();
    }
    state_.physics.state = work.physics.state();
    ++state_.step;
    if (unrecoverable()) {
        mark_failure(FailureMode::knock_over);
    }
}

}  // namespace armada::sim
