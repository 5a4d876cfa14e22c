#pragma once

// The rewind target (paper eq. 5): t* = the latest evaluated step t with
// lambda(t) <= ratio * lambda(t0), never reaching back into steps a human
// controlled; when none qualifies, the floor (the episode start, or the end
// of the last human-controlled stretch).

#include <span>

namespace armada::float_core {

struct IndexPoint {
    int step = 0;
    double index = 0.0;
};

// history: evaluated steps in increasing order (those at or after t0 are ignored).
// floor: the last step a human controlled (0 when none); t* >= floor.
// Returns t* in [floor, t0); 0 is the episode start.
int rewind_step(std::span<const IndexPoint> history, int t0, double index_t0, double ratio, int floor = 0);

}  // namespace armada::float_core
