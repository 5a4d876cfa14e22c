#include "armada/sim/world.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "armada/common/choice.hpp"

namespace armada::sim {

namespace {

constexpr double grasp_radius = 0.02;    // horizontal slack for a grasp
constexpr double finger_radius = 0.015;  // the fingertips' footprint when pushing
constexpr double min_ee_height = 0.01;   // fingertips stay above the table
constexpr double carry_offset = 0.01;    // grasped object's centre below the end effector

double rest_height(const Object& object) {
    return object.upright ? object.size.z() / 2.0 : object.size.x() / 2.0;
}

bool graspable(const Object& object) {
    return object.kind == ObjectKind::cube || object.kind == ObjectKind::distractor;
}

double horizontal_distance(const Vec3& a, const Vec3& b) {
    return std::hypot(a.x() - b.x(), a.y() - b.y());
}

}  // namespace

namespace {

constexpr std::array<Choice<Task>, 3> tasks{
    {{"pick_place", Task::pick_place}, {"push", Task::push}, {"drawer", Task::drawer}}};

}  // namespace

const std::vector<std::string>& task_names() {
    static const std::vector<std::string> names = choice_names(tasks);
    return names;
}

Result<Task> parse_task(const std::string& name) {
    if (const auto task = parse_choice(tasks, name)) {
        return *task;
    }
    return Error{fmt::format("unknown task '{}' (expected {})", name, choice_list(tasks))};
}

std::string task_name(Task task) {
    return std::string(name_of(tasks, task));
}

Result<Engine> parse_engine(const std::string& name) {
    if (const auto engine = parse_choice(engines, name)) {
        return *engine;
    }
    return Error{fmt::format("unknown simulation engine '{}' (expected {})", name, choice_list(engines))};
}

std::string engine_name(Engine engine) {
    return std::string(name_of(engines, engine));
}

FailureOptions standard_failure_mix() {
    FailureOptions f;
    f.slip_rate = 0.1;
    f.knock_over_rate = 0.05;
    f.stall_rate = 0.05;
    f.wrong_target_rate = 0.05;
    f.lighting_change_rate = 0.05;
    f.stuck_drawer_rate = 0.05;
    f.distractors = 1;
    return f;
}

std::vector<std::string> failure_flags(const FailureOptions& f) {
    std::vector<std::string> flags;
    for (const auto& r : failure_rates) {
        flags.emplace_back(r.flag);
        flags.push_back(fmt::format("{}", f.*r.rate));
    }
    flags.insert(flags.end(), {"--distractors", std::to_string(f.distractors)});
    return flags;
}

std::array<double, 6> rot6d_from_yaw(double yaw) {
    // Pointing down: x axis (cos, sin, 0), y axis (sin, -cos, 0), z axis (0, 0, -1).
    const double c = std::cos(yaw);
    const double s = std::sin(yaw);
    return {c, s, 0.0, s, -c, 0.0};
}

World::World(Task task, std::uint32_t seed, const FailureOptions& failures, Engine engine) : failures_(failures) {
    if (task == Task::drawer && engine != Engine::mujoco) {
        throw std::runtime_error("the drawer task runs on the mujoco engine only (--engine mujoco)");
    }
    state_.engine = engine;
    state_.task = task;
    state_.rng.seed(seed);
    auto& rng = state_.rng;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    state_.ee = Vec3(-0.05 + 0.1 * unit(rng), -0.25 + 0.05 * unit(rng), 0.25 + 0.05 * unit(rng));
    state_.texture_seed = static_cast<std::uint32_t>(rng());
    state_.lighting.brightness = 0.8 + 0.4 * unit(rng);
    for (double& t : state_.lighting.tint) {
        t = 0.9 + 0.2 * unit(rng);
    }
    place_objects(rng);

    // Plan at most one injected failure: the forced one, else one drawn by rate.
    FailureMode planned = failures.force;
    if (planned == FailureMode::none) {
        double draw = unit(rng);
        for (const auto& r : failure_rates) {
            if (draw < failures.*r.rate) {
                planned = r.mode;
                break;
            }
            draw -= failures.*r.rate;
        }
    }
    if (task == Task::drawer) {
        // Nothing on the table to knock over or mistake for the handle.
        failures_.distractors = 0;
        if (planned == FailureMode::knock_over || planned == FailureMode::wrong_target) {
            planned = FailureMode::none;
        }
    } else if (planned == FailureMode::stuck_drawer) {
        planned = FailureMode::none;  // no drawer to jam
    }
    state_.planned_failure = planned;
    if (planned != FailureMode::none) {
        state_.failure_trigger_step = 10 + static_cast<int>(unit(rng) * 30.0);
    }
    if (planned == FailureMode::wrong_target && failures_.distractors == 0) {
        failures_.distractors = 1;  // a wrong target needs somewhere to go
    }
    for (int d = 0; d < failures_.distractors; ++d) {
        Object distractor;
        distractor.kind = ObjectKind::distractor;
        distractor.size = Vec3(0.04, 0.04, 0.06);
        distractor.color = {0.2 + 0.6 * unit(rng), 0.7, 0.2 + 0.3 * unit(rng)};
        for (int attempt = 0; attempt < 50; ++attempt) {
            distractor.position = Vec3(-0.3 + 0.6 * unit(rng), -0.2 + 0.4 * unit(rng), 0.03);
            bool clear = true;
            for (const auto& other : state_.objects) {
                clear = clear && horizontal_distance(other.position, distractor.position) > 0.12;
            }
            if (clear) break;
        }
        state_.objects.push_back(distractor);
    }
    if (engine == Engine::mujoco) {
        build_physics(seed);
    }
}

void World::place_objects(std::mt19937& rng) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    Object item;
    Object target;
    if (state_.task == Task::drawer) {
        // A cabinet across the table, its drawer facing the arm: the handle
        // is a vertical bar the fingers close on from either side.
        item.kind = ObjectKind::drawer;
        item.size = Vec3(0.016, 0.016, 0.06);
        item.color = {0.2, 0.2, 0.22};
        item.position = Vec3(-0.2 + 0.4 * unit(rng), 0.08 * unit(rng), 0.09);
        target.kind = ObjectKind::cabinet;
        target.size = Vec3(0.26, 0.24, 0.16);
        target.color = {0.35 + 0.2 * unit(rng), 0.5 + 0.2 * unit(rng), 0.6 + 0.2 * unit(rng)};
        target.position = item.position;
        state_.objects = {item, target};
        return;
    }
    if (state_.task == Task::pick_place) {
        item.kind = ObjectKind::cube;
        item.size = Vec3(0.04, 0.04, 0.08);  // a tall block: it can be knocked over
        item.color = {0.15, 0.2 + 0.2 * unit(rng), 0.85};
        target.kind = ObjectKind::bin;
        target.size = Vec3(0.14, 0.14, 0.05);
        target.color = {0.6, 0.45, 0.25};
    } else {
        item.kind = ObjectKind::puck;
        item.size = Vec3(0.06, 0.06, 0.03);
        item.color = {0.8, 0.3, 0.2 + 0.3 * unit(rng)};
        target.kind = ObjectKind::goal;
        target.size = Vec3(0.12, 0.12, 0.002);
        target.color = {0.3, 0.8, 0.3};
    }
    item.yaw = -0.5 + unit(rng);
    item.position = Vec3(-0.25 + 0.5 * unit(rng), -0.12 + 0.24 * unit(rng), 0.0);
    do {
        target.position = Vec3(-0.3 + 0.6 * unit(rng), -0.15 + 0.3 * unit(rng), 0.0);
    } while (horizontal_distance(item.position, target.position) < 0.2);
    item.position.z() = rest_height(item);
    target.position.z() = target.size.z() / 2.0;
    state_.objects = {item, target};
}

void World::step(const Action& action) {
    const double max_step = max_speed * dt;
    Vec3 delta = action.delta;
    if (delta.norm() > max_step) {
        delta *= max_step / delta.norm();
    }
    const Vec3 from = state_.ee;
    Vec3 to = from + delta;
    to.x() = std::clamp(to.x(), -table_half_extent, table_half_extent);
    to.y() = std::clamp(to.y(), -table_half_extent, table_half_extent);
    to.z() = std::clamp(to.z(), min_ee_height, 0.5);
    if (state_.engine == Engine::mujoco) {
        const SceneState before = state_;  // a step MuJoCo fails leaves the world as it was
        try {
            step_physics(to, std::clamp(action.gripper, 0.0, 1.0));
        } catch (...) {
            state_ = before;
            throw;
        }
        return;
    }
    state_.ee = to;
    push_objects(from, to);
    update_grasp(std::clamp(action.gripper, 0.0, 1.0));
    if (state_.held >= 0) {
        auto& held = state_.objects[static_cast<std::size_t>(state_.held)];
        held.position = state_.ee - Vec3(0, 0, carry_offset);
        held.position.z() = std::max(held.position.z(), rest_height(held));
    }
    maybe_inject();
    ++state_.step;
    if (unrecoverable()) {
        mark_failure(FailureMode::knock_over);  // no-op when a slip already toppled it
    }
}

void World::update_grasp(double command) {
    const double before = state_.gripper;
    state_.gripper += std::clamp(command - state_.gripper, -0.5, 0.5);
    if (before < 0.5 && state_.gripper >= 0.5 && state_.held < 0) {
        for (std::size_t k = 0; k < state_.objects.size(); ++k) {
            const auto& object = state_.objects[k];
            const double top = object.position.z() + object.size.z() / 2.0;
            if (graspable(object) && object.upright && horizontal_distance(object.position, state_.ee) < grasp_radius &&
                state_.ee.z() < top + 0.01 && state_.ee.z() > object.position.z() - 0.02) {
                state_.held = static_cast<int>(k);
                break;
            }
        }
    } else if (state_.gripper < 0.5 && state_.held >= 0) {
        auto& object = state_.objects[static_cast<std::size_t>(state_.held)];
        state_.held = -1;
        const auto& bin = state_.objects[1];
        const bool over_bin = state_.task == Task::pick_place &&
                              std::abs(object.position.x() - bin.position.x()) < bin.size.x() / 2.0 &&
                              std::abs(object.position.y() - bin.position.y()) < bin.size.y() / 2.0;
        // A drop from high up topples a tall block unless the bin catches it.
        const double drop = object.position.z() - rest_height(object);
        if (!over_bin && drop > 0.1) {
            object.upright = false;
        }
        object.position.z() = rest_height(object);
    }
}

void World::push_objects(const Vec3& from, const Vec3& to) {
    const Vec3 motion = to - from;
    const double moved = std::hypot(motion.x(), motion.y());
    for (std::size_t k = 0; k < state_.objects.size(); ++k) {
        auto& object = state_.objects[k];
        if (static_cast<int>(k) == state_.held || object.kind == ObjectKind::bin || object.kind == ObjectKind::goal ||
            !object.upright) {
            continue;
        }
        const double top = object.position.z() + object.size.z() / 2.0;
        const double reach = object.size.x() / 2.0 + finger_radius;
        if (to.z() > top - 0.005 || horizontal_distance(object.position, to) > reach || moved < 1e-9) {
            continue;
        }
        // An open gripper centred over a block straddles it: the fingers pass by.
        if (graspable(object) && state_.gripper < 0.5 && horizontal_distance(object.position, to) < grasp_radius) {
            continue;
        }
        // Contact while moving sideways: a puck slides along, a tall block hit
        // low and fast topples over; otherwise it is shoved out of the way.
        if (object.kind == ObjectKind::cube && to.z() < top - 0.03 && moved > 0.6 * max_speed * dt) {
            object.upright = false;
            object.position.z() = rest_height(object);
            object.yaw = std::atan2(motion.y(), motion.x());
            continue;
        }
        const Vec3 direction(motion.x() / moved, motion.y() / moved, 0.0);
        const Vec3 offset = object.position - to;
        const double along = offset.x() * direction.x() + offset.y() * direction.y();
        object.position.x() += direction.x() * std::max(0.0, reach - along);
        object.position.y() += direction.y() * std::max(0.0, reach - along);
        if (std::abs(object.position.x()) > table_half_extent || std::abs(object.position.y()) > table_half_extent) {
            object.upright = false;  // off the table: gone
            object.position.z() = -0.5;
        }
    }
}

void World::maybe_inject() {
    if (state_.planned_failure == FailureMode::none || state_.step < state_.failure_trigger_step) {
        return;
    }
    auto& item = state_.objects[0];
    switch (state_.planned_failure) {
        case FailureMode::slip:
            if (state_.held == 0 && state_.failure == FailureMode::none) {
                state_.held = -1;
                state_.gripper = 0.0;
                item.upright = std::uniform_real_distribution<double>(0.0, 1.0)(state_.rng) < 0.5;
                item.position.z() = rest_height(item);
                mark_failure(FailureMode::slip);
            }
            break;
        case FailureMode::knock_over:
            if (state_.failure == FailureMode::none && state_.held < 0 &&
                horizontal_distance(item.position, state_.ee) < 0.08) {
                if (state_.task == Task::pick_place) {
                    item.upright = false;
                    item.position.z() = rest_height(item);
                } else {
                    item.position += Vec3(0.6, 0.0, 0.0);  // shoved off the table
                    item.upright = false;
                    item.position.z() = -0.5;
                }
                mark_failure(FailureMode::knock_over);
            }
            break;
        case FailureMode::lighting_change: change_lighting_when_due(); break;
        case FailureMode::stall:
        case FailureMode::wrong_target:
        case FailureMode::none: break;  // the controller acts these out (see controllers.hpp)
        case FailureMode::drop:
        case FailureMode::collision:
        case FailureMode::stuck_drawer: break;  // MuJoCo's physics only; never planned here
    }
}

void World::change_lighting_when_due() {
    if (state_.step == state_.failure_trigger_step) {
        state_.lighting.brightness *= 0.45;
        state_.lighting.tint = {1.3, 0.9, 0.7};
    }
}

void World::reset_scene(const SceneState& snapshot) {
    const bool jammed = snapshot.planned_failure == FailureMode::stuck_drawer;
    state_ = snapshot;
    state_.planned_failure = FailureMode::none;
    if (jammed) free_jammed_drawer();
}

void World::mark_failure(FailureMode mode) {
    if (state_.failure_step < 0 && mode != FailureMode::none) {
        state_.failure = mode;
        state_.failure_step = state_.step;
    }
}

double World::drawer_opening() const {
    if (state_.task != Task::drawer) {
        return 0.0;
    }
    return state_.objects[1].position.y() - state_.objects[0].position.y();
}

bool World::unrecoverable() const {
    return !state_.objects[0].upright;
}

bool World::success() const {
    const auto& item = state_.objects[0];
    const auto& target = state_.objects[1];
    if (!item.upright || state_.held == 0) {
        return false;
    }
    if (state_.task == Task::drawer) {
        return drawer_opening() >= drawer_open;
    }
    if (state_.task == Task::pick_place) {
        return std::abs(item.position.x() - target.position.x()) < target.size.x() / 2.0 - 0.01 &&
               std::abs(item.position.y() - target.position.y()) < target.size.y() / 2.0 - 0.01 &&
               item.position.z() < 0.1;
    }
    return horizontal_distance(item.position, target.position) < 0.045;
}

}  // namespace armada::sim
