#pragma once

// Who moves the arm: the scripted expert (demonstrations with natural
// variation; from any state, so it is also the recovery controller a
// simulated operator uses) and the imitation policy (nearest-neighbour
// behaviour cloning over demonstration states, executing sampled action
// chunks; corrections are added as more demonstrations).

#include <cstdint>
#include <random>
#include <vector>

#include "armada/sim/world.hpp"

namespace armada::sim {

struct ExpertStyle {
    double speed = 1.0;          // fraction of the speed limit
    double approach_height = 0.12;
    double pause_probability = 0.0;  // per step: hold still (demonstrations)
    Vec3 via_offset = Vec3::Zero();  // bends the path, fading as the goal nears
};

ExpertStyle random_style(std::mt19937& rng);

class ScriptedExpert {
public:
    explicit ScriptedExpert(ExpertStyle style = {}, std::uint32_t seed = 0) : style_(style), rng_(seed) {}
    // target: the object it goes for (0 normally; a distractor for a wrong target).
    Action act(const SceneState& state, int target = 0);

private:
    Action pick_place(const SceneState& state, int target);
    Action push(const SceneState& state);
    Action move_towards(const SceneState& state, const Vec3& goal, double gripper);

    ExpertStyle style_;
    std::mt19937 rng_;
    int pause_left_ = 0;
};

// The policy's view of the state: what the robot could estimate from its sensors.
std::vector<double> policy_features(const SceneState& state, int target = 0);

struct DemoStep {
    std::vector<double> features;
    Action action;
    double weight = 1.0;  // post-training's sample weight (Sirius-style reweighting); 0 leaves it out
};
using Demonstration = std::vector<DemoStep>;

class NearestNeighbourPolicy {
public:
    static constexpr int chunk = 2;  // Ta: steps executed per sampled chunk

    NearestNeighbourPolicy(std::vector<Demonstration> demos, std::uint32_t seed, double noise = 0.002);
    void add_demonstration(Demonstration demo) { demos_.push_back(std::move(demo)); }
    void reset() { queued_.clear(); }
    // Restarts the sampling noise: a robot reseeds per episode, so an episode
    // depends on its own seed only.
    void reseed(std::uint32_t seed) {
        rng_.seed(seed);
        queued_.clear();
    }

    // The next action; a new chunk is sampled every `chunk` steps.
    Action act(const SceneState& state, int target = 0);
    // A chunk sampled for this state without executing it.
    std::vector<Action> sample_chunk(const SceneState& state, int target = 0);
    // `count` chunks of `horizon` actions predicted for this state, drawn from
    // `rng` so the executed rollout is unchanged: the batches STAC compares.
    std::vector<std::vector<Action>> sample_chunks(const SceneState& state, int target, int count, int horizon,
                                                   std::mt19937& rng) const;
    std::size_t size() const { return demos_.size(); }

private:
    std::vector<Action> draw(const std::vector<double>& features, int horizon, std::mt19937& rng) const;

    std::vector<Demonstration> demos_;
    std::mt19937 rng_;
    double noise_;
    std::vector<Action> queued_;
};

}  // namespace armada::sim
