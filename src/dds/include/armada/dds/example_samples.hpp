#pragma once

// Deterministic samples of every topic type with every field set, for the
// `armada doctor` self-check, the CDR round-trip tests and benchmarks.
// Equal seeds give equal samples, so a receiver can check what it got.

#include <cstdint>

#include "armada/dds/topics.hpp"

namespace armada::dds {

template <class T>
T example_sample(std::uint32_t seed);

}  // namespace armada::dds
