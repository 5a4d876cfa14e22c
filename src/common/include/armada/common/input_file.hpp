#pragma once

// A file armada reads whole (a recording, a library, a configuration, an
// episode): a regular file no larger than a bound, checked before reading,
// so that /dev/zero, a FIFO or a file larger than what is sane end in an
// error naming it rather than in memory exhaustion.

#include <cstdint>
#include <string>

#include "armada/common/result.hpp"

namespace armada {

// Its size; an Error (the reason, for the caller to put after the path) when
// it is missing, not a regular file, or over max_bytes.
Result<std::uintmax_t> input_file_size(const std::string& path, std::uintmax_t max_bytes);

}  // namespace armada
