#pragma once

// MuJoCo's fatal errors, made to happen on purpose: tests of what armada
// does when MuJoCo fails inside a step.

#include <mujoco/mujoco.h>

namespace armada::test {

// While it lives, MuJoCo runs out of stack (its fatal error) in the middle
// of a world step: the control callback, which runs inside every
// mj_forward and mj_step1, asks for more stack than there is from its
// sixth call on (the world's restore and the first physics steps pass).
class OverflowMujocoStack {
public:
    OverflowMujocoStack() {
        calls = 0;
        mjcb_control = [](const mjModel*, mjData* d) {
            if (++calls > 5) mj_stackAlloc(d, d->nstack + 1);
        };
    }
    ~OverflowMujocoStack() { mjcb_control = nullptr; }
    OverflowMujocoStack(const OverflowMujocoStack&) = delete;
    OverflowMujocoStack& operator=(const OverflowMujocoStack&) = delete;

private:
    static inline int calls = 0;
};

}  // namespace armada::test
