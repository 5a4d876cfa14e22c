#pragma once

// Who moves the arm: the scripted expert (demonstrations with natural
// variation; from any state, so it is also the recovery controller a
// simulated operator uses) and the imitation policy (nearest-neighbour
// behaviour cloning over demonstration states, executing sampled action
// chunks; corrections are added as more demonstrations).

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "armada/sim/camera.hpp"
#include "armada/sim/world.hpp"

namespace armada::sim {

struct ExpertStyle {
    double speed = 1.0;  // fraction of the speed limit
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
    Action drawer(const SceneState& state);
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

// What rollouts drive: an imitation policy executing sampled action chunks.
// `target` is the object it goes for (a distractor once a wrong-target
// failure strikes: the policy mistakes it for the object).
class ImitationPolicy {
public:
    virtual ~ImitationPolicy() = default;

    virtual std::string kind() const = 0;
    // Ta: steps executed per sampled chunk; STAC's batches are sampled at this period.
    virtual int chunk() const = 0;
    // Forgets the queued chunk.
    virtual void reset() = 0;
    // And restarts the sampling noise: a robot reseeds per episode, so an
    // episode depends on its own seed only.
    virtual void reseed(std::uint32_t seed) = 0;
    // The next action; a new chunk is sampled every chunk() steps.
    virtual Action act(const SceneState& state, int target = 0) = 0;
    // `count` chunks of `horizon` actions predicted for this state, drawn from
    // `rng` so the executed rollout is unchanged: the batches STAC compares.
    virtual std::vector<std::vector<Action>> sample_chunks(const SceneState& state, int target, int count, int horizon,
                                                           std::mt19937& rng) const = 0;
    // The policy's own latent of what the cameras see (FLOAT's embedding);
    // nullopt when it has none and a separate encoder must stand in.
    virtual std::optional<std::vector<float>> embed(const CameraImages& /*images*/, const SceneState& /*state*/) const {
        return std::nullopt;
    }
    // An independent copy in the same state (counterfactual rollouts run one).
    virtual std::unique_ptr<ImitationPolicy> clone() const = 0;
};

class NearestNeighbourPolicy final : public ImitationPolicy {
public:
    static constexpr int chunk_steps = 2;

    NearestNeighbourPolicy(std::vector<Demonstration> demos, std::uint32_t seed, double noise = 0.002);
    void add_demonstration(Demonstration demo) { demos_.push_back(std::move(demo)); }

    std::string kind() const override { return "nearest_neighbour"; }
    int chunk() const override { return chunk_steps; }
    void reset() override { queued_.clear(); }
    void reseed(std::uint32_t seed) override {
        rng_.seed(seed);
        queued_.clear();
    }
    Action act(const SceneState& state, int target = 0) override;
    // A chunk sampled for this state without executing it.
    std::vector<Action> sample_chunk(const SceneState& state, int target = 0);
    std::vector<std::vector<Action>> sample_chunks(const SceneState& state, int target, int count, int horizon,
                                                   std::mt19937& rng) const override;
    std::unique_ptr<ImitationPolicy> clone() const override { return std::make_unique<NearestNeighbourPolicy>(*this); }
    std::size_t size() const { return demos_.size(); }

private:
    std::vector<Action> draw(const std::vector<double>& features, int horizon, std::mt19937& rng) const;

    std::vector<Demonstration> demos_;
    std::mt19937 rng_;
    double noise_;
    std::vector<Action> queued_;
};

}  // namespace armada::sim
