#include "armada/sim/controllers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace armada::sim {

namespace {

double horizontal(const Vec3& a, const Vec3& b) {
    return std::hypot(a.x() - b.x(), a.y() - b.y());
}

}  // namespace

ExpertStyle random_style(std::mt19937& rng) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    ExpertStyle style;
    style.speed = 0.55 + 0.4 * unit(rng);
    style.approach_height = 0.1 + 0.05 * unit(rng);
    style.pause_probability = 0.03 * unit(rng);
    style.via_offset = Vec3(0.08 * (unit(rng) - 0.5), 0.08 * (unit(rng) - 0.5), 0.04 * unit(rng));
    return style;
}

Action ScriptedExpert::move_towards(const SceneState& state, const Vec3& goal, double gripper) {
    Vec3 target = goal;
    // A bend in long horizontal moves that fades out as the goal nears: paths
    // differ between demonstrations, while the final approach stays straight.
    const double distance = horizontal(goal, state.ee);
    if (distance > 0.05) {
        target += style_.via_offset * std::min(1.0, (distance - 0.05) / 0.25);
    }
    Vec3 delta = target - state.ee;
    const double step = World::max_speed * World::dt * style_.speed;
    if (delta.norm() > step) {
        delta *= step / delta.norm();
    }
    return {delta, gripper};
}

Action ScriptedExpert::act(const SceneState& state, int target) {
    if (pause_left_ > 0) {
        --pause_left_;
        return {Vec3::Zero(), state.gripper >= 0.5 ? 1.0 : 0.0};
    }
    if (std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < style_.pause_probability) {
        pause_left_ = 1 + static_cast<int>(rng_() % 3);
    }
    switch (state.task) {
        case Task::pick_place: return pick_place(state, target);
        case Task::push: return push(state);
        case Task::drawer: return drawer(state);
    }
    return {};
}

Action ScriptedExpert::drawer(const SceneState& state) {
    const auto& handle = state.objects[0];
    const double opening = state.objects[1].position.y() - handle.position.y();
    if (opening >= World::drawer_open + 0.015) {
        if (state.gripper >= 0.5) {
            return {Vec3::Zero(), 0.0};  // let go of the handle
        }
        return move_towards(state, Vec3(state.ee.x(), state.ee.y() - 0.02, 0.25), 0.0);
    }
    if (state.held == 0) {
        // Pull straight out along the drawer's slide.
        Action pull = move_towards(
            state, Vec3(handle.position.x(), state.objects[1].position.y() - 0.2, handle.position.z()), 1.0);
        pull.delta *= 0.6;
        return pull;
    }
    // Over the handle high enough to clear the cabinet, then down on it and close.
    const double clear = std::max(style_.approach_height, 0.24);
    const double above_limit = state.ee.z() < clear - 0.01 ? 0.015 : 0.008;
    if (horizontal(state.ee, handle.position) > above_limit) {
        if (state.ee.z() < clear - 0.02 && horizontal(state.ee, handle.position) > 0.03) {
            return move_towards(state, Vec3(state.ee.x(), state.ee.y(), clear), 0.0);
        }
        return move_towards(state, Vec3(handle.position.x(), handle.position.y(), clear), 0.0);
    }
    if (state.ee.z() > handle.position.z() + 0.004) {
        Action down = move_towards(state, handle.position, 0.0);
        down.delta *= 0.5;
        return down;
    }
    return {Vec3::Zero(), 1.0};
}

Action ScriptedExpert::pick_place(const SceneState& state, int target) {
    const auto& item = state.objects[static_cast<std::size_t>(target)];
    const auto& bin = state.objects[1];
    const double carry_height = 0.16;
    if (state.held == target) {
        const Vec3 above_bin(bin.position.x(), bin.position.y(), carry_height);
        if (horizontal(state.ee, above_bin) > 0.012) {
            // Lift first, then travel: the block clears the bin's wall.
            if (state.ee.z() < carry_height - 0.03) {
                return move_towards(state, Vec3(state.ee.x(), state.ee.y(), carry_height), 1.0);
            }
            return move_towards(state, above_bin, 1.0);
        }
        if (state.ee.z() > 0.11) {
            return move_towards(state, Vec3(above_bin.x(), above_bin.y(), 0.1), 1.0);
        }
        return {Vec3::Zero(), 0.0};  // release over the bin
    }
    const bool in_bin = std::abs(item.position.x() - bin.position.x()) < bin.size.x() / 2.0 &&
                        std::abs(item.position.y() - bin.position.y()) < bin.size.y() / 2.0;
    if (in_bin || !item.upright) {
        // Done (or nothing left to do): back up and wait.
        return move_towards(state, Vec3(state.ee.x(), state.ee.y(), 0.25), 0.0);
    }
    const double grasp_height = item.position.z() + 0.01;
    // Hysteresis: start down within 8 mm, keep going down within 15 mm.
    const double above_limit = state.ee.z() < style_.approach_height - 0.01 ? 0.015 : 0.008;
    if (horizontal(state.ee, item.position) > above_limit) {
        // Travel high, then come down on the block from above (never sideways into it).
        const double height = std::max(style_.approach_height, item.position.z() + item.size.z() / 2.0 + 0.04);
        if (state.ee.z() < height - 0.02 && horizontal(state.ee, item.position) > 0.03) {
            return move_towards(state, Vec3(state.ee.x(), state.ee.y(), height), 0.0);
        }
        return move_towards(state, Vec3(item.position.x(), item.position.y(), height), 0.0);
    }
    if (state.ee.z() > grasp_height + 0.004) {
        Action down = move_towards(state, Vec3(item.position.x(), item.position.y(), grasp_height), 0.0);
        down.delta *= 0.5;  // the last few centimetres slowly, as a careful operator would
        return down;
    }
    return {Vec3::Zero(), 1.0};  // close on it
}

Action ScriptedExpert::push(const SceneState& state) {
    const auto& puck = state.objects[0];
    const auto& goal = state.objects[1];
    Vec3 direction = goal.position - puck.position;
    direction.z() = 0.0;
    const double remaining = direction.norm();
    if (!puck.upright || remaining < 0.03) {
        return move_towards(state, Vec3(state.ee.x(), state.ee.y(), 0.2), 0.0);
    }
    direction /= remaining;
    const double behind = puck.size.x() / 2.0 + 0.03;
    const Vec3 pre_push(puck.position.x() - direction.x() * behind, puck.position.y() - direction.y() * behind, 0.015);
    // Lateral error of the fingers from the line through puck and goal.
    const Vec3 offset = state.ee - puck.position;
    const double along = offset.x() * direction.x() + offset.y() * direction.y();
    const double lateral = std::abs(offset.x() * direction.y() - offset.y() * direction.x());
    const bool aligned = along < 0.0 && lateral < 0.012 && state.ee.z() < 0.03;
    if (aligned) {
        const Vec3 through(goal.position.x(), goal.position.y(), 0.015);
        return move_towards(state, through, 0.0);
    }
    if (horizontal(state.ee, pre_push) > 0.01) {
        // Go around the puck at a safe height, then down behind it.
        const Vec3 over(pre_push.x(), pre_push.y(), 0.07);
        if (state.ee.z() < 0.05 && horizontal(state.ee, pre_push) > 0.03) {
            return move_towards(state, Vec3(state.ee.x(), state.ee.y(), 0.07), 0.0);
        }
        return move_towards(state, over, 0.0);
    }
    return move_towards(state, pre_push, 0.0);
}

std::vector<double> policy_features(const SceneState& state, int target) {
    const auto& item = state.objects[static_cast<std::size_t>(target)];
    const auto& goal = state.objects[1];
    // Weighted for the nearest-neighbour match: where the gripper is relative to
    // the object matters most (fine alignment), where it is in the room least.
    constexpr double absolute = 2.0;
    constexpr double relative = 30.0;
    constexpr double to_goal = 5.0;
    return {absolute * state.ee.x(),
            absolute * state.ee.y(),
            absolute * state.ee.z(),
            state.gripper,
            state.held == target ? 2.0 : 0.0,
            relative * (item.position.x() - state.ee.x()),
            relative * (item.position.y() - state.ee.y()),
            relative * (item.position.z() - state.ee.z()),
            to_goal * (goal.position.x() - item.position.x()),
            to_goal * (goal.position.y() - item.position.y())};
}

NearestNeighbourPolicy::NearestNeighbourPolicy(std::vector<Demonstration> demos, std::uint32_t seed, double noise)
    : demos_(std::move(demos)), rng_(seed), noise_(noise) {}

std::vector<Action> NearestNeighbourPolicy::draw(const std::vector<double>& features, int horizon,
                                                 std::mt19937& rng) const {
    struct Candidate {
        double distance;
        std::size_t demo;
        std::size_t step;
    };
    constexpr std::size_t k = 5;
    std::vector<Candidate> best;
    for (std::size_t d = 0; d < demos_.size(); ++d) {
        for (std::size_t s = 0; s < demos_[d].size(); ++s) {
            if (demos_[d][s].weight <= 0.0) {
                continue;
            }
            double distance = 0.0;
            for (std::size_t f = 0; f < features.size(); ++f) {
                const double diff = features[f] - demos_[d][s].features[f];
                distance += diff * diff;
            }
            if (best.size() < k || distance < best.back().distance) {
                best.push_back({distance, d, s});
                std::sort(best.begin(), best.end(),
                          [](const Candidate& a, const Candidate& b) { return a.distance < b.distance; });
                if (best.size() > k) {
                    best.pop_back();
                }
            }
        }
    }
    std::vector<Action> actions;
    if (best.empty()) {
        actions.assign(static_cast<std::size_t>(horizon), Action{});
        return actions;
    }
    // Closer (and heavier) neighbours are likelier; several chunks for one state differ.
    std::vector<double> weights;
    for (const auto& c : best) {
        weights.push_back(demos_[c.demo][c.step].weight * std::exp(-std::sqrt(c.distance) / 0.05));
    }
    std::discrete_distribution<std::size_t> pick(weights.begin(), weights.end());
    const auto& chosen = best[pick(rng)];
    std::normal_distribution<double> jitter(0.0, noise_);
    const auto& demo = demos_[chosen.demo];
    for (int i = 0; i < horizon; ++i) {
        const std::size_t s = std::min(demo.size() - 1, chosen.step + static_cast<std::size_t>(i));
        Action action = demo[s].action;
        action.delta += Vec3(jitter(rng), jitter(rng), jitter(rng));
        actions.push_back(action);
    }
    return actions;
}

std::vector<Action> NearestNeighbourPolicy::sample_chunk(const SceneState& state, int target) {
    return draw(policy_features(state, target), chunk_steps, rng_);
}

std::vector<std::vector<Action>> NearestNeighbourPolicy::sample_chunks(const SceneState& state, int target, int count,
                                                                       int horizon, std::mt19937& rng) const {
    const auto features = policy_features(state, target);
    std::vector<std::vector<Action>> chunks;
    for (int n = 0; n < count; ++n) {
        chunks.push_back(draw(features, horizon, rng));
    }
    return chunks;
}

Action NearestNeighbourPolicy::act(const SceneState& state, int target) {
    if (queued_.empty()) {
        queued_ = sample_chunk(state, target);
        std::reverse(queued_.begin(), queued_.end());
    }
    const Action next = queued_.back();
    queued_.pop_back();
    return next;
}

}  // namespace armada::sim
