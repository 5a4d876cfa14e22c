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
// A gripped object this far from the TCP has left the grip.
constexpr double lost_grip_distance = 0.03;
// Pressing harder than this on what the arm must not touch is a collision
// (the expert's hardest contact, placing or brushing, stays below it: docs/sim.md).
constexpr double collision_newtons = 25.0;
// A jammed drawer's slide holds against the arm's pull; a free one runs at this.
constexpr double jammed_slide_friction = 60.0;
constexpr double free_slide_friction = 0.3;
// The handle this far behind the arm's pull: the drawer does not follow.
constexpr double drawer_strain = 0.02;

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

// The table's surface this episode: wood-like checkers, a gradient or a
// plain top, speckled or not, in a range of browns, greys and blues.
mujoco::SurfaceLook table_look(std::mt19937& rng) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    static constexpr std::array<std::array<double, 3>, 4> bases{{
        {0.3, 0.42, 0.55},   // wood (BGR)
        {0.42, 0.42, 0.42},  // grey laminate
        {0.5, 0.4, 0.3},     // blue-grey
        {0.25, 0.35, 0.4},   // dark oak
    }};
    static constexpr std::array<const char*, 3> patterns{"checker", "gradient", "flat"};
    mujoco::SurfaceLook look;
    const auto& base = bases[static_cast<std::size_t>(unit(rng) * bases.size()) % bases.size()];
    const double shade = 0.85 + 0.3 * unit(rng);
    const double contrast = 0.8 + 0.15 * unit(rng);
    for (std::size_t c = 0; c < 3; ++c) {
        look.color1[c] = std::min(1.0, base[c] * shade);
        look.color2[c] = look.color1[c] * contrast;
        look.speckle_color[c] = look.color1[c] * 0.6;
    }
    look.pattern = patterns[static_cast<std::size_t>(unit(rng) * patterns.size()) % patterns.size()];
    look.repeat = 3 + static_cast<int>(unit(rng) * 6.0);
    look.speckle = unit(rng) < 0.5 ? 0.02 + 0.08 * unit(rng) : 0.0;
    return look;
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
        body.slide_friction = object.kind == ObjectKind::drawer && state_.planned_failure == FailureMode::stuck_drawer
                                  ? jammed_slide_friction
                                  : free_slide_friction;
        body.object = object;
        scene.bodies.push_back(body);
    }
    scene.table = table_look(rng);
    const double grey = 0.2 + 0.2 * unit(rng);
    scene.floor.color1 = scene.floor.color2 = {grey, grey * (0.95 + 0.1 * unit(rng)), grey};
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
    const Vec3 item_before = state_.objects[0].position;
    mujoco::advance(work.physics, from, ik.joints, finger_opening(*state_.physics.model, state_), dt);
    state_.physics.joint_targets = to_array(ik.joints);
    read_back(work.physics, state_);
    if (slip_now) {
        mark_failure(FailureMode::slip);
    }
    observe_failures(work.physics, to, gripper_command, item_before);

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

// Failures read from the physics, whatever caused them: the grip lost, an
// object let go of away from the target, a hard collision, a drawer that
// does not follow the pull.
void World::observe_failures(const mujoco::PhysicsData& physics, const Vec3& target, double gripper_command,
                             const Vec3& item_before) {
    const bool holding_on = gripper_command >= held_gripper;
    if (state_.gripped >= 0 && state_.held != state_.gripped) {
        const Object& gripped = state_.objects[static_cast<std::size_t>(state_.gripped)];
        if (!holding_on) {
            // Let go: over the bin (or low, set down) it is placed; else it falls.
            const Object& target_object = state_.objects[1];
            const bool over_target =
                state_.task == Task::pick_place &&
                std::abs(gripped.position.x() - target_object.position.x()) < target_object.size.x() / 2.0 &&
                std::abs(gripped.position.y() - target_object.position.y()) < target_object.size.y() / 2.0;
            const bool in_the_air = gripped.position.z() > gripped.size.z() / 2.0 + 0.03;
            if (gripped.kind != ObjectKind::drawer && !over_target && in_the_air) {
                mark_failure(FailureMode::drop);
            }
            state_.gripped = -1;
        } else if ((gripped.position - state_.ee).norm() > lost_grip_distance) {
            mark_failure(FailureMode::slip);  // still told to hold it, and it is gone
            state_.gripped = -1;
        }
    } else if (!holding_on && state_.held < 0) {
        state_.gripped = -1;
    }
    if (holding_on && state_.held >= 0) {
        state_.gripped = state_.held;
    }
    // Pulled on, the handle left behind and hardly moving: the drawer will not come.
    const Object& handle = state_.objects[0];
    if (state_.task == Task::drawer && state_.gripped == 0 && drawer_opening() < drawer_open &&
        target.y() < handle.position.y() - drawer_strain && item_before.y() - handle.position.y() < 0.002) {
        mark_failure(FailureMode::stuck_drawer);
    }
    std::vector<std::size_t> obstacles;
    for (std::size_t k = 1; k < state_.objects.size(); ++k) {
        if (state_.objects[k].kind != ObjectKind::goal) obstacles.push_back(k);
    }
    if (mujoco::collision_force(physics, obstacles, state_.gripped) > collision_newtons) {
        mark_failure(FailureMode::collision);
    }
}

void World::free_jammed_drawer() {
    if (state_.engine != Engine::mujoco || !state_.physics.model) return;
    mujoco::EpisodeScene scene = state_.physics.model->scene();
    bool jammed = false;
    for (auto& body : scene.bodies) {
        jammed = jammed || body.slide_friction != free_slide_friction;
        body.slide_friction = free_slide_friction;
    }
    if (!jammed) return;
    // The same bodies and joints: the state vector carries over unchanged.
    auto model = mujoco::PhysicsModel::build(scene, state_.physics.model->scene_file());
    if (!model) throw std::runtime_error(model.error().message);
    state_.physics.model = model.value();
}

}  // namespace armada::sim
