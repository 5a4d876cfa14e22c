#pragma once

// How the fleet's simulated people judge what they see, without DDS. They
// read the simulation's ground truth (a person at the cell sees whether the
// robot was really failing) and, with probability `error`, get it wrong: the
// noise of human judgement (docs/operator.md, "Judgement").

#include <armada/msg/episode.h>

#include <cstdint>
#include <random>

namespace armada::operator_app {

class Judgement {
public:
    // error in [0, 1]; 0 judges exactly as the ground truth says.
    Judgement(double error, std::uint32_t seed);

    // After an alert: was the robot really failing? The simulation's
    // counterfactual says whether the policy, left alone, would have finished.
    bool robot_was_failing(bool policy_would_succeed);

    // An episode that ended without a verdict (the step cap): the reviewer's
    // verdict. A failure nobody was alerted to is a missed failure.
    msg::Verdict review(bool task_done, bool alerted);

private:
    bool mistaken();

    double error_;
    std::mt19937 rng_;
};

}  // namespace armada::operator_app
